#pragma once
// The files of one committed revision (docs/output-format.md) and their integrity:
//   extrinsics.json, extrinsics.yaml   every camera: T_base_cam, its 1σ, the intrinsics it was
//                                      solved with (intrinsics_source: refined | given)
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

#include "calib/core/extrinsics.hpp"
#include "calib/io/extrinsics_file.hpp"

namespace spancal::daemon {

inline constexpr const char* kManifestFile = "SHA256SUMS";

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

// Every file of a revision, in writing order, SHA256SUMS last; `notes` says what was left out
// and why (a camera mrcal cannot express). Throws InputError naming the camera whose intrinsics
// the solution lacks: a revision without them would pair the extrinsics with the wrong ones.
struct RevisionContent {
  std::vector<std::pair<std::string, std::string>> files;  // name, content
  std::vector<std::string> notes;
};
RevisionContent revisionContent(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta);
// The manifest of `files` in sha256sum's format: "<hash>  <name>\n" each.
std::string manifestText(const std::vector<std::pair<std::string, std::string>>& files);

// Verifies a revision folder: every line of its SHA256SUMS (files present, hashes equal), both
// extrinsics files listed and verified by their own checksum, of one commit. `expect_revision`
// >= 0: their revision must be that number. Throws InputError naming the folder and file.
CommitRecord verifyRevisionDir(const std::filesystem::path& dir, int expect_revision = -1);

}  // namespace spancal::daemon
