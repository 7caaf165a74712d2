#pragma once
// The files of one committed revision (docs/output-format.md) and their integrity:
//   extrinsics.json, extrinsics.yaml   every camera: T_base_cam, its 1σ, the intrinsics it was
//                                      solved with (intrinsics_source: refined | given)
//   solution.json                      the solve's result record (calib/io/result_record.hpp):
//                                      what every consumer of the revision reads
//   camera_<name>.yaml                 one camera alone, OpenCV (calib/io/camera_model_file.hpp)
//   camera_<name>.cameramodel          the same for mrcal (not for a camera with skew)
//   SHA256SUMS                         `sha256sum -c SHA256SUMS` checks every file above
// The two extrinsics files also keep their own checksum (FNV-1a 64: for YAML of the bytes
// before the final `checksum:` line, for JSON of the document without its `checksum` key as
// nlohmann::json::dump() prints it), which the commit store and older readers use; a reader
// that checks the manifest needs neither.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "calib/core/error.hpp"
#include "calib/core/extrinsics.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/io/result_record.hpp"

namespace spancal::daemon {

inline constexpr const char* kManifestFile = "SHA256SUMS";
// In spancald's `[output] dir`: the link to the revision in use (commit_store.hpp).
inline constexpr const char* kCurrentLink = "current";

struct CommitRecord {
  int revision = 0;
  std::string created;
  std::string session_id;
  std::string method;
  std::string checksum;  // of extrinsics.json (its own, "fnv1a64:…")
};

std::uint64_t fnv1a64(std::string_view bytes);
std::string checksumText(std::string_view bytes);  // "fnv1a64:<16 hex digits>"
std::string sha256Hex(std::string_view bytes);     // 64 lower-case hex digits

// The two extrinsics file bodies of one revision, checksums included.
std::string committedJson(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta);
std::string committedYaml(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta);

// Parse and verify a committed file's text; throw InputError (naming `name`) on any defect:
// syntax, missing checksum, checksum mismatch.
CommitRecord verifyCommittedJson(const std::string& text, const std::string& name);
CommitRecord verifyCommittedYaml(const std::string& text, const std::string& name);
CommitRecord verifyCommittedFile(const std::filesystem::path& file);  // by extension

// Every file of a revision, in writing order, SHA256SUMS last: the result record as
// solution.json and the files derived from its solution; `notes` says what was left out and why
// (a camera mrcal cannot express). Throws InputError naming the camera whose intrinsics the
// solution lacks (a revision without them would pair the extrinsics with the wrong ones), or
// when `meta` names another session than the record. The commit and `spancal solve` both write
// this.
struct RevisionContent {
  std::vector<std::pair<std::string, std::string>> files;  // name, content
  std::vector<std::string> notes;
};
RevisionContent revisionContent(const ResultRecord& record, const ExtrinsicsMetadata& meta);
// The manifest of `files` in sha256sum's format: "<hash>  <name>\n" each.
std::string manifestText(const std::vector<std::pair<std::string, std::string>>& files);

// Verifies a revision folder: every line of its SHA256SUMS (files present, hashes equal), both
// extrinsics files listed and verified by their own checksum, of one commit. `expect_revision`
// >= 0: their revision must be that number. Throws InputError naming the folder and file.
CommitRecord verifyRevisionDir(const std::filesystem::path& dir, int expect_revision = -1);

// A revision committed before the result record was part of one (its SHA256SUMS lists no
// solution.json). Its files still verify; what each consumer does with it is in
// docs/output-format.md ("What reads a revision").
class RevisionPredatesRecord : public InputError {
 public:
  using InputError::InputError;
  int revision = 0;
};

// One committed revision's result: the record, as every consumer of the revision reads it.
struct CommittedResult {
  std::filesystem::path dir;  // the revision folder, resolved
  CommitRecord commit;        // extrinsics.json's revision, commit date, session, method
  ResultRecord record;        // solution.json
};

// THE reader of a committed revision (the rig check, status, history, the exports, `spancal
// verify` and `compare`, the report's diff, the demo): verifyRevisionDir, then solution.json,
// which SHA256SUMS must list, of the same session as extrinsics.json and with its cameras'
// T_base_cam and intrinsics. Throws RevisionPredatesRecord for a revision without it, and
// InputError naming the folder and file for anything else.
CommittedResult readCommittedResult(const std::filesystem::path& dir, int expect_revision = -1);

// The revision folder `path` names, resolved once (a commit meanwhile cannot give a reader files
// of two revisions): a revision folder itself, a file in one (extrinsics.json, or the
// `[output] dir`'s extrinsics.json link), or spancald's `[output] dir` (its current revision).
// Throws InputError when it is none of these.
std::filesystem::path resolveRevisionDir(const std::filesystem::path& path);

}  // namespace spancal::daemon
