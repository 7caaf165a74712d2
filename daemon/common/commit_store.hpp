#pragma once
// The committed calibration and its history (docs/daemon.md, "Commit store";
// docs/output-format.md).
//
//   <dir>/history/r<NNNNNN>/           one committed revision, whole (revision_files.hpp):
//                                      extrinsics.{json,yaml}, solution.json (the result record),
//                                      camera_<name>.{yaml,cameramodel}, SHA256SUMS
//   <dir>/current -> history/r<NNNNNN> the revision in use (a relative symbolic link)
//   <dir>/extrinsics.yaml, .json       links to current/extrinsics.*, for existing readers
//   <dir>/history/last_revision        the highest revision number ever started
//
// A commit writes the revision into a temporary folder in history/ (every file fsync'ed, then
// the folder), renames the folder to r<NNNNNN> (fsync history/), then makes it current by
// rename(2) of a temporary link (made in history/) over `current` (fsync <dir>), the only change
// to <dir> itself a commit makes (what a PathChanged= on <dir> sees): one revision becomes current
// in one step, and a reader that opens `current` once and its files relative to it (openat) never
// sees files of two revisions. A crash at any point leaves the previous revision current. Repair at
// start (docs/reliability.md): the checksums decide, never the newest name. Every revision folder
// is verified (SHA256SUMS and the extrinsics files' own checksums); the newest verified revision is
// the one in use; `current` is moved only to a revision newer than every verified file `current`
// holds, so a valid current revision is never rolled back (a damaged current revision is left as it
// is and said so: the repair log names the file). A revision is stored once, in history/ (the link
// is not a copy), so there is no second copy to restore. Revision numbers are never reused: the
// highest one ever started is kept in history/last_revision (written before any file of a new
// revision), and a new revision is above it and above every folder name found. Pruning removes a
// revision by renaming its folder to a temporary name first, then deleting it; temporaries (files,
// folders, links) are removed at start, so an interrupted pruning leaves nothing behind for good.
// The layout before revision folders (history/r<NNNNNN>.{json,yaml}, regular current files) is
// migrated at start: each complete pair becomes a revision folder (without camera model files:
// those files did not record the given intrinsics), files that verify as no complete pair go to
// history/legacy/. Files get the configured mode, folders that mode plus search where it grants
// read; the group comes from the directory's set-gid bit (set at start, inherited by new folders),
// so a file never appears with the wrong group, not even between create and rename.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "daemon/common/revision_files.hpp"

namespace spancal::daemon {

struct CommitStoreOptions {
  std::filesystem::path dir;
  unsigned mode = 0640;
  std::optional<std::uint32_t> gid;
  int history = 20;
};

class CommitStore {
 public:
  // Creates the folders, sets the group, removes stale temporaries, migrates the old layout and
  // finishes an interrupted commit. Throws InputError naming the folder.
  explicit CommitStore(CommitStoreOptions options);

  int staleRemoved() const { return stale_removed_; }
  bool repaired() const { return repaired_; }
  // What the start-up repair did, one line each (empty: nothing); for the log.
  const std::vector<std::string>& repairLog() const { return repair_log_; }

  // The current revision, verified whole. Throws InputError when `current` exists but does not
  // verify; currentOrNone() returns nullopt then.
  std::optional<CommitRecord> current() const;
  std::optional<CommitRecord> currentOrNone() const;
  // The highest revision number ever used (folders, the persisted mark, the current link).
  int highWaterMark() const;
  // Writes a new revision of the result record `record` (its session's, solution.json, and the
  // files derived from it: revisionContent) and makes it current; returns it. Refuses a
  // solution with no cameras, non-finite numbers or without its intrinsics (InputError), before
  // writing anything.
  CommitRecord commit(const ResultRecord& record);
  // Revisions in history/, newest first (a folder that does not verify is listed with an empty
  // checksum).
  std::vector<CommitRecord> history() const;
  std::filesystem::path revisionDir(int revision) const;
  // What the last commit left out (e.g. a camera mrcal cannot express), for the log.
  const std::vector<std::string>& lastCommitNotes() const { return notes_; }
  const CommitStoreOptions& options() const { return options_; }

 private:
  void removeTemporaries();
  void migrateLegacy();
  void repair();
  void prune();
  void makeCurrent(int revision);
  void ensureCompatLinks();
  std::filesystem::path makeDir(const std::filesystem::path& p) const;
  int currentTarget() const;  // the revision `current` names, -1 without one
  CommitStoreOptions options_;
  int stale_removed_ = 0;
  bool repaired_ = false;
  std::vector<std::string> repair_log_;
  std::vector<std::string> notes_;
};

// "r000012" -> 12; -1 for any other name.
int revisionOfDirName(const std::string& name);

}  // namespace spancal::daemon
