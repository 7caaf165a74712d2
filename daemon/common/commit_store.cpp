#include "daemon/common/commit_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHighWaterFile = "last_revision";  // in history/
constexpr const char* kLegacyDir = "legacy";             // in history/

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string() + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

[[noreturn]] void failErrno(const fs::path& p, const char* call) {
  throw InputError(p.string() + ": " + call + " failed: " + std::strerror(errno));
}

void fsyncDir(const fs::path& d) {
  const int fd = ::open(d.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) failErrno(d, "open");
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  errno = saved;
  if (rc != 0) failErrno(d, "fsync");
}

std::string tempName(const std::string& what) {
  std::random_device rd;
  return std::string(kAtomicTempPrefix) + what + "-" + std::to_string(rd());
}

// Replaces (or creates) the symbolic link `at` by one to `target` in one rename(2). The
// temporary link is made in `scratch` (history/), not beside `at`: the only change a watcher of
// <dir> sees during a commit is then the rename onto `current` (systemd's PathChanged= on
// <dir>, docs/output-format.md). Dangling there, it resolves once renamed into place.
void replaceSymlink(const fs::path& at, const std::string& target, const fs::path& scratch) {
  const fs::path tmp = scratch / tempName(at.filename().string());
  if (::symlink(target.c_str(), tmp.c_str()) != 0) failErrno(tmp, "symlink");
  if (::rename(tmp.c_str(), at.c_str()) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    failErrno(at, "rename");
  }
  fsyncDir(at.parent_path());
  fsyncDir(scratch);
}

std::string revisionName(int revision) {
  char name[16];
  std::snprintf(name, sizeof name, "r%06d", revision);
  return name;
}

// "r000012.json" (the layout before revision folders) -> 12; -1 for any other name.
int legacyRevision(const std::string& n, std::string* ext = nullptr) {
  if (n.size() != 12 || n[7] != '.' || revisionOfDirName(n.substr(0, 7)) < 0) return -1;
  const std::string e = n.substr(8);
  if (e != "json" && e != "yaml") return -1;
  if (ext) *ext = e;
  return revisionOfDirName(n.substr(0, 7));
}

std::optional<CommitRecord> verifiedFileOrNone(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  try {
    return verifyCommittedFile(p);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::optional<CommitRecord> verifiedDirOrNone(const fs::path& d, int revision,
                                              std::string* why = nullptr) {
  try {
    return verifyRevisionDir(d, revision);
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    return std::nullopt;
  }
}

bool finite(const ExtrinsicsSolution& s) {
  for (const auto& c : s.cameras) {
    if (!c.T_base_cam.matrix().allFinite() || !c.covariance.allFinite() || !std::isfinite(c.rms_px))
      return false;
  }
  return std::isfinite(s.sigma0_px);
}

// A folder's permission bits for files of mode m: search wherever read is granted.
unsigned dirBits(unsigned m) {
  return 0700 | (m & 0070) | ((m & 0040) ? 0010 : 0) | (m & 0007) | ((m & 0004) ? 0001 : 0);
}

bool isSymlink(const fs::path& p) {
  std::error_code ec;
  return fs::is_symlink(fs::symlink_status(p, ec));
}

}  // namespace

int revisionOfDirName(const std::string& n) {
  if (n.size() != 7 || n[0] != 'r') return -1;
  for (std::size_t i = 1; i < 7; ++i)
    if (n[i] < '0' || n[i] > '9') return -1;
  return std::atoi(n.c_str() + 1);
}

CommitStore::CommitStore(CommitStoreOptions options) : options_(std::move(options)) {
  std::error_code ec;
  fs::create_directories(options_.dir / "history", ec);
  if (ec) throw InputError(options_.dir.string() + ": cannot create: " + ec.message());
  if (options_.gid) {
    // Set-gid, so every file and folder created inside gets the group at creation.
    const unsigned dmode = 02000 | dirBits(options_.mode);
    for (const fs::path& d : {options_.dir, options_.dir / "history"}) {
      // Already right (tmpfiles.d sets it; the unit's RestrictSUIDSGID= forbids us to)?
      struct stat st {};
      if (::stat(d.c_str(), &st) == 0 && st.st_gid == *options_.gid && (st.st_mode & S_ISGID))
        continue;
      if (::chown(d.c_str(), static_cast<uid_t>(-1), static_cast<gid_t>(*options_.gid)) != 0)
        throw InputError(d.string() + ": cannot give it group " + std::to_string(*options_.gid) +
                         " (is the service a member of that group?)");
      if (::chmod(d.c_str(), dmode) != 0) throw InputError(d.string() + ": chmod failed");
    }
  }
  removeTemporaries();
  migrateLegacy();
  repair();
  if (currentTarget() >= 0) ensureCompatLinks();
}

void CommitStore::removeTemporaries() {
  // Files, folders (a revision being written or pruned) and links (the next `current`).
  for (const fs::path& d : {options_.dir, options_.dir / "history"}) {
    std::error_code ec;
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().filename().string().rfind(kAtomicTempPrefix, 0) == 0) stale.push_back(e.path());
    for (const auto& p : stale)
      if (fs::remove_all(p, ec) > 0 && !ec) ++stale_removed_;
  }
}

fs::path CommitStore::revisionDir(int revision) const {
  return options_.dir / "history" / revisionName(revision);
}

fs::path CommitStore::makeDir(const fs::path& p) const {
  const unsigned bits = dirBits(options_.mode);
  if (::mkdir(p.c_str(), bits) != 0) failErrno(p, "mkdir");
  // The umask may have narrowed the bits; keep the inherited set-gid bit when widening them.
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) failErrno(p, "stat");
  if ((st.st_mode & 0777) != bits && ::chmod(p.c_str(), bits | (st.st_mode & S_ISGID)) != 0)
    failErrno(p, "chmod (the service's umask narrows folder modes: set UMask=0027 or wider)");
  return p;
}

int CommitStore::currentTarget() const {
  std::error_code ec;
  const fs::path t = fs::read_symlink(options_.dir / kCurrentLink, ec);
  if (ec || t.parent_path() != "history") return -1;
  return revisionOfDirName(t.filename().string());
}

void CommitStore::makeCurrent(int revision) {
  replaceSymlink(options_.dir / kCurrentLink, "history/" + revisionName(revision),
                 options_.dir / "history");
  ensureCompatLinks();
}

void CommitStore::ensureCompatLinks() {
  for (const char* name : {kExtrinsicsYaml, kExtrinsicsJson}) {
    const fs::path at = options_.dir / name;
    const std::string target = std::string(kCurrentLink) + "/" + name;
    std::error_code ec;
    if (isSymlink(at) && fs::read_symlink(at, ec) == target) continue;
    replaceSymlink(at, target, options_.dir / "history");
  }
}

std::optional<CommitRecord> CommitStore::current() const {
  // Through the link's target, read once: a commit swapping `current` meanwhile cannot give
  // this check files of two revisions.
  if (!isSymlink(options_.dir / kCurrentLink)) return std::nullopt;
  const int r = currentTarget();
  if (r < 0)
    throw InputError((options_.dir / kCurrentLink).string() +
                     ": does not name a folder history/rNNNNNN");
  return verifyRevisionDir(revisionDir(r), r);
}

std::optional<CommitRecord> CommitStore::currentOrNone() const {
  try {
    return current();
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

int CommitStore::highWaterMark() const {
  int mark = std::max(0, currentTarget());
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir / "history", ec)) {
    const std::string n = e.path().filename().string();
    mark = std::max({mark, revisionOfDirName(n), legacyRevision(n)});
  }
  std::ifstream in(options_.dir / "history" / kHighWaterFile);
  int stored = 0;
  if (in >> stored) mark = std::max(mark, stored);
  return mark;
}

std::vector<CommitRecord> CommitStore::history() const {
  std::vector<CommitRecord> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir / "history", ec)) {
    const int r = revisionOfDirName(e.path().filename().string());
    if (r < 0) continue;
    if (const auto v = verifiedDirOrNone(e.path(), r))
      out.push_back(*v);
    else
      out.push_back(CommitRecord{r, "", "", "", ""});
  }
  std::sort(out.begin(), out.end(),
            [](const CommitRecord& a, const CommitRecord& b) { return a.revision > b.revision; });
  return out;
}

// The layout before revision folders: each complete pair into a folder of its own.
void CommitStore::migrateLegacy() {
  const fs::path hist = options_.dir / "history";
  std::vector<fs::path> legacy;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(hist, ec))
    if (legacyRevision(e.path().filename().string()) >= 0) legacy.push_back(e.path());
  for (const char* name : {kExtrinsicsYaml, kExtrinsicsJson})
    if (!isSymlink(options_.dir / name) && fs::is_regular_file(options_.dir / name, ec))
      legacy.push_back(options_.dir / name);
  if (legacy.empty()) return;
  struct Pair {
    std::optional<fs::path> yaml, json;
    CommitRecord y, j;
  };
  std::map<int, Pair> pairs;
  for (const auto& p : legacy) {
    const auto r = verifiedFileOrNone(p);
    if (!r) continue;
    Pair& c = pairs[r->revision];
    if (p.extension() == ".yaml" && !c.yaml) c.yaml = p, c.y = *r;
    if (p.extension() == ".json" && !c.json) c.json = p, c.j = *r;
  }
  std::set<int> migrated;
  for (const auto& [rev, c] : pairs) {
    if (!c.yaml || !c.json || c.y.session_id != c.j.session_id || c.y.created != c.j.created)
      continue;
    std::error_code e2;
    if (!fs::exists(revisionDir(rev), e2)) {
      std::vector<std::pair<std::string, std::string>> files{{kExtrinsicsJson, readAll(*c.json)},
                                                             {kExtrinsicsYaml, readAll(*c.yaml)}};
      files.emplace_back(kManifestFile, manifestText(files));
      const fs::path tmp = makeDir(hist / tempName(revisionName(rev)));
      for (const auto& [name, content] : files)
        writeFileAtomically(tmp / name, content, options_.mode);
      if (::rename(tmp.c_str(), revisionDir(rev).c_str()) != 0)
        failErrno(revisionDir(rev), "rename");
      fsyncDir(hist);
      repair_log_.push_back("migrated revision " + std::to_string(rev) + " to history/" +
                            revisionName(rev) + "/ (written before camera model files: none)");
    }
    migrated.insert(rev);
  }
  // Nothing is deleted that is not in a folder now: the rest is kept for a person to look at.
  for (const auto& p : legacy) {
    const auto r = verifiedFileOrNone(p);
    if (r && migrated.count(r->revision)) {
      fs::remove(p, ec);
      continue;
    }
    if (!fs::exists(hist / kLegacyDir)) makeDir(hist / kLegacyDir);
    const std::string name = (p.parent_path() == hist ? "" : "current-") + p.filename().string();
    fs::rename(p, hist / kLegacyDir / name, ec);
    repair_log_.push_back(p.string() + " is part of no complete revision; moved to history/" +
                          kLegacyDir + "/" + name);
  }
  fsyncDir(hist);
  fsyncDir(options_.dir);
}

void CommitStore::repair() {
  std::map<int, CommitRecord> valid;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir / "history", ec)) {
    const int r = revisionOfDirName(e.path().filename().string());
    if (r < 0) continue;
    if (const auto v = verifiedDirOrNone(e.path(), r)) valid[r] = *v;
  }
  const int target = currentTarget();
  const bool has_link = isSymlink(options_.dir / kCurrentLink);
  if (valid.empty()) {
    if (has_link)
      repair_log_.push_back("no complete revision anywhere; `current` is left as it is");
    return;
  }
  const int newest = valid.rbegin()->first;
  if (target == newest) return;
  if (target >= 0 && valid.count(target)) {
    makeCurrent(newest);
    repaired_ = true;
    repair_log_.push_back("finished the interrupted commit of revision " + std::to_string(newest) +
                          " (its folder was complete; `current` still named revision " +
                          std::to_string(target) + ")");
    return;
  }
  // `current` is missing, names nothing, or its revision does not verify.
  std::string why = "no `current` link";
  int held = -1;
  if (target >= 0) {
    verifiedDirOrNone(revisionDir(target), target, &why);
    for (const char* name : {kExtrinsicsJson, kExtrinsicsYaml})
      if (const auto r = verifiedFileOrNone(revisionDir(target) / name))
        held = std::max(held, r->revision);
  } else if (has_link) {
    why = "`current` does not name a folder history/rNNNNNN";
  }
  if (held > newest) {
    repair_log_.push_back("revision " + std::to_string(held) + " is damaged (" + why +
                          "); left as is, not rolled back to revision " + std::to_string(newest));
    return;
  }
  makeCurrent(newest);
  repaired_ = true;
  repair_log_.push_back("made revision " + std::to_string(newest) + " current (" + why + ")");
}

CommitRecord CommitStore::commit(const ResultRecord& record) {
  const ExtrinsicsSolution& solution = record.solution;
  if (solution.cameras.empty()) throw InputError("commit refused: the solution has no cameras");
  if (!finite(solution)) throw InputError("commit refused: the solution has non-finite values");
  ExtrinsicsMetadata meta;
  meta.session_id = record.session_id;
  meta.created = utcNowIso8601();
  meta.revision = highWaterMark() + 1;
  const RevisionContent content = revisionContent(record, meta);  // may refuse: nothing written
  // The number is taken before any file of it exists: a crash from here on never lets a later
  // commit reuse it for other content.
  const fs::path hist = options_.dir / "history";
  writeFileAtomically(hist / kHighWaterFile, std::to_string(meta.revision) + "\n", options_.mode);
  const fs::path tmp = makeDir(hist / tempName(revisionName(meta.revision)));
  for (const auto& [name, text] : content.files)
    writeFileAtomically(tmp / name, text, options_.mode);
  const fs::path dir = revisionDir(meta.revision);
  if (::rename(tmp.c_str(), dir.c_str()) != 0) failErrno(dir, "rename");
  fsyncDir(hist);
  makeCurrent(meta.revision);
  notes_ = content.notes;
  prune();
  return verifyCommittedJson(content.files.front().second, "committed revision");
}

void CommitStore::prune() {
  // By every folder name, verified or not (an interrupted commit or pruning leaves none: they
  // work under temporary names).
  std::set<int> revisions;
  std::error_code ec;
  const fs::path hist = options_.dir / "history";
  for (const auto& e : fs::directory_iterator(hist, ec)) {
    const int r = revisionOfDirName(e.path().filename().string());
    if (r >= 0) revisions.insert(r);
  }
  const std::size_t keep = static_cast<std::size_t>(std::max(options_.history, 1));
  const int cur = currentTarget();
  std::size_t kept = 0;
  for (auto it = revisions.rbegin(); it != revisions.rend(); ++it) {
    if (kept < keep || *it == cur) {
      ++kept;
      continue;
    }
    const fs::path doomed = hist / tempName("prune-" + revisionName(*it));
    if (::rename(revisionDir(*it).c_str(), doomed.c_str()) == 0) fs::remove_all(doomed, ec);
  }
}

}  // namespace spancal::daemon
