#pragma once
// The committed extrinsics and their history (docs/daemon.md, "Commit store").
//
//   <dir>/extrinsics.yaml, extrinsics.json        the current calibration
//   <dir>/history/r<NNNNNN>.yaml, r<NNNNNN>.json  every committed revision (newest `history`)
//
// Each file is replaced atomically (calib/io/atomic_file.hpp), so a reader sees a previous
// version or the new one, whole. Both carry a checksum (FNV-1a 64 of the content; for YAML
// the bytes before the final `checksum:` line, for JSON the document without its `checksum`
// key, as nlohmann::json::dump() prints it), so a reader can tell a complete file from
// anything else. A commit writes the history copy first and the current files last: a crash
// at any point leaves the previous current files in place.
// Repair at start (docs/reliability.md): the checksums decide, never the newest file name.
// Every copy of every revision (the current pair and history) is verified; the newest revision
// with a verified YAML and a verified JSON of the same commit is the one in use; the current
// pair is rewritten only to that revision and only when it is newer than every verified
// current file, so a valid current pair is never rolled back; a missing or damaged history copy
// of it is restored from the current pair. Revision numbers are never reused: the highest one
// ever started is kept in history/last_revision (written before any file of a new revision),
// and a new revision is above it and above every file name found. Pruning counts revisions by
// every history file name, so an interrupted pruning leaves nothing behind for good.
// Files get the configured mode; the group comes from the directory's set-gid bit (set at
// start), so a file never appears with the wrong group, not even between create and rename.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "calib/io/extrinsics_file.hpp"

namespace spancal::daemon {

struct CommitRecord {
  int revision = 0;
  std::string created;
  std::string session_id;
  std::string method;
  std::string checksum;
};

std::uint64_t fnv1a64(std::string_view bytes);
std::string checksumText(std::string_view bytes);  // "fnv1a64:<16 hex digits>"

// The two file bodies of one revision, checksums included.
std::string committedJson(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta);
std::string committedYaml(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta);

// Parse and verify a committed file's text; throw InputError (naming `name`) on any defect:
// syntax, missing checksum, checksum mismatch.
CommitRecord verifyCommittedJson(const std::string& text, const std::string& name);
CommitRecord verifyCommittedYaml(const std::string& text, const std::string& name);
CommitRecord verifyCommittedFile(const std::filesystem::path& file);  // by extension

struct CommitStoreOptions {
  std::filesystem::path dir;
  unsigned mode = 0640;
  std::optional<std::uint32_t> gid;
  int history = 20;
};

class CommitStore {
 public:
  // Creates the folders, sets the group, removes stale temporaries and repairs the current
  // pair from history when a commit was interrupted. Throws InputError naming the folder.
  explicit CommitStore(CommitStoreOptions options);

  int staleRemoved() const { return stale_removed_; }
  bool repaired() const { return repaired_; }
  // What the start-up repair did, one line each (empty: nothing); for the log.
  const std::vector<std::string>& repairLog() const { return repair_log_; }

  // The current revision (verified), if any. Throws InputError when extrinsics.json exists but
  // does not verify; currentOrNone() returns nullopt then.
  std::optional<CommitRecord> current() const;
  std::optional<CommitRecord> currentOrNone() const;
  // The highest revision number ever used (files or the persisted mark).
  int highWaterMark() const;
  // Writes a new revision (history first, then the current pair); returns it. Refuses a
  // solution with no cameras or non-finite numbers (InputError), before writing anything.
  CommitRecord commit(const ExtrinsicsSolution& solution, const std::string& session_id);
  // Revisions in history/, newest first (unverifiable files are listed with an empty checksum).
  std::vector<CommitRecord> history() const;
  std::filesystem::path historyFile(int revision, const std::string& ext) const;
  const CommitStoreOptions& options() const { return options_; }

 private:
  void repair();
  void prune();
  CommitStoreOptions options_;
  int stale_removed_ = 0;
  bool repaired_ = false;
  std::vector<std::string> repair_log_;
};

}  // namespace spancal::daemon
