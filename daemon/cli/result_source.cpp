#include "daemon/cli/result_source.hpp"

#include "calib/core/error.hpp"
#include "calib/io/session.hpp"
#include "daemon/common/revision_files.hpp"

namespace spancal::cli {

namespace fs = std::filesystem;

ResultSource readResultSource(const fs::path& path, const std::string& what) {
  std::error_code ec;
  fs::path dir = fs::canonical(path, ec);
  if (ec) throw InputError(path.string() + ": " + ec.message());
  if (fs::is_regular_file(dir, ec)) dir = dir.parent_path();
  ResultSource out;
  // A solved session whose files went elsewhere (`spancal solve --out`), or solved before the
  // offline solve wrote a manifest: the session's own record, checked against the session. With
  // a manifest (`spancal solve` into the session folder) it is read as a revision is.
  if (!fs::exists(dir / daemon::kManifestFile, ec) && fs::exists(dir / kSessionFile, ec)) {
    const Session s = loadSession(dir);
    out.file = dir / kResultRecordFile;
    if (!fs::exists(out.file, ec))
      throw InputError(out.file.string() + ": missing: solve the session first (`spancal solve " +
                       dir.string() + "`)");
    out.record = readResultRecord(out.file);
    const std::string mismatch = recordMismatch(out.record, s);
    if (!mismatch.empty())
      throw InputError(out.file.string() + ": not this session's result: " + mismatch +
                       "; solve it again (`spancal solve " + dir.string() + "`)");
    return out;
  }
  const fs::path rev = daemon::resolveRevisionDir(path);
  try {
    daemon::CommittedResult c = daemon::readCommittedResult(rev);
    out.record = std::move(c.record);
    out.file = rev / kResultRecordFile;
    out.revision = c.commit.revision;
    return out;
  } catch (const daemon::RevisionPredatesRecord& e) {
    throw InputError(what + " refused: " + e.what() +
                     " (its extrinsics.json alone may lack the camera models and covariance the "
                     "extrinsics belong to)");
  }
}

}  // namespace spancal::cli
