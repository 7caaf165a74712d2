#include "daemon/spancald/commit_store.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

constexpr const char* kChecksumKey = "checksum";
constexpr const char* kHighWaterFile = "last_revision";  // in history/
constexpr std::string_view kYamlChecksumLine = "checksum: \"";

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string() + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// "r000012.json" -> 12; -1 for any other name.
int revisionOfName(const std::string& n, std::string* ext = nullptr) {
  if (n.size() != 12 || n[0] != 'r' || n[7] != '.') return -1;
  const std::string e = n.substr(8);
  if (e != "json" && e != "yaml") return -1;
  for (int i = 1; i < 7; ++i)
    if (n[static_cast<std::size_t>(i)] < '0' || n[static_cast<std::size_t>(i)] > '9') return -1;
  if (ext) *ext = e;
  return std::atoi(n.c_str() + 1);
}

std::optional<CommitRecord> verifiedOrNone(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  try {
    return verifyCommittedFile(p);
  } catch (const std::exception&) {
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

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string checksumText(std::string_view bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx",
                static_cast<unsigned long long>(fnv1a64(bytes)));
  return buf;
}

std::string committedJson(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta) {
  nlohmann::json j = extrinsicsToJson(s, meta);
  j[kChecksumKey] = checksumText(j.dump());
  return j.dump(2) + "\n";
}

std::string committedYaml(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta) {
  std::string y = extrinsicsToYaml(s, meta);
  if (y.empty() || y.back() != '\n') y += '\n';
  return y + std::string(kYamlChecksumLine) + checksumText(y) + "\"\n";
}

CommitRecord verifyCommittedJson(const std::string& text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains(kChecksumKey) || !j[kChecksumKey].is_string())
    throw InputError(name + ": no checksum");
  const std::string stored = j[kChecksumKey];
  j.erase(kChecksumKey);
  if (checksumText(j.dump()) != stored)
    throw InputError(name + ": checksum mismatch (the file is damaged or was edited)");
  CommitRecord r;
  try {
    r.revision = j.at("revision").get<int>();
    r.created = j.at("created").get<std::string>();
    r.session_id = j.at("session_id").get<std::string>();
    r.method = j.at("method").get<std::string>();
    if (!j.at("cameras").is_array() || j.at("cameras").empty())
      throw InputError(name + ": no cameras");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": " + e.what());
  }
  r.checksum = stored;
  return r;
}

CommitRecord verifyCommittedYaml(const std::string& text, const std::string& name) {
  const std::size_t at = text.rfind(std::string("\n") + std::string(kYamlChecksumLine));
  if (at == std::string::npos) throw InputError(name + ": no checksum line");
  const std::string body = text.substr(0, at + 1);
  const std::size_t start = at + 1 + kYamlChecksumLine.size();
  const std::size_t end = text.find('"', start);
  if (end == std::string::npos || text.compare(end, std::string::npos, "\"\n") != 0)
    throw InputError(name + ": malformed checksum line");
  const std::string stored = text.substr(start, end - start);
  if (checksumText(body) != stored)
    throw InputError(name + ": checksum mismatch (the file is damaged or was edited)");
  CommitRecord r;
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw InputError(name + ": OpenCV cannot read it");
    if (std::string(fs["format"]) != "spancal-extrinsics")
      throw InputError(name + ": wrong format");
    r.revision = static_cast<int>(fs["revision"]);
    r.created = std::string(fs["created"]);
    r.session_id = std::string(fs["session_id"]);
    r.method = std::string(fs["method"]);
    const cv::FileNode cams = fs["cameras"];
    if (!cams.isSeq() || cams.size() == 0) throw InputError(name + ": no cameras");
    for (const auto& c : cams) {
      cv::Mat T;
      c["T_base_cam"] >> T;
      if (T.rows != 4 || T.cols != 4) throw InputError(name + ": T_base_cam is not 4x4");
    }
  } catch (const cv::Exception& e) {
    throw InputError(name + ": OpenCV: " + e.what());
  }
  r.checksum = stored;
  return r;
}

CommitRecord verifyCommittedFile(const fs::path& file) {
  const std::string text = readAll(file);
  if (file.extension() == ".json") return verifyCommittedJson(text, file.string());
  return verifyCommittedYaml(text, file.string());
}

CommitStore::CommitStore(CommitStoreOptions options) : options_(std::move(options)) {
  std::error_code ec;
  fs::create_directories(options_.dir / "history", ec);
  if (ec) throw InputError(options_.dir.string() + ": cannot create: " + ec.message());
  if (options_.gid) {
    // Directory mode: the file mode plus search permission where read is granted, set-gid so
    // every file created inside gets the group at creation.
    const unsigned m = options_.mode;
    const unsigned dmode =
        02000 | 0700 | (m & 0070) | ((m & 0040) ? 0010 : 0) | (m & 0007) | ((m & 0004) ? 0001 : 0);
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
  stale_removed_ =
      removeStaleTemporaries(options_.dir) + removeStaleTemporaries(options_.dir / "history");
  repair();
}

fs::path CommitStore::historyFile(int revision, const std::string& ext) const {
  char name[32];
  std::snprintf(name, sizeof name, "r%06d.%s", revision, ext.c_str());
  return options_.dir / "history" / name;
}

std::optional<CommitRecord> CommitStore::current() const {
  const fs::path p = options_.dir / kExtrinsicsJson;
  if (!fs::exists(p)) return std::nullopt;
  return verifyCommittedFile(p);
}

std::optional<CommitRecord> CommitStore::currentOrNone() const {
  return verifiedOrNone(options_.dir / kExtrinsicsJson);
}

int CommitStore::highWaterMark() const {
  int mark = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir / "history", ec))
    mark = std::max(mark, revisionOfName(e.path().filename().string()));
  {
    std::ifstream in(options_.dir / "history" / kHighWaterFile);
    int stored = 0;
    if (in >> stored) mark = std::max(mark, stored);
  }
  for (const char* name : {kExtrinsicsYaml, kExtrinsicsJson})
    if (const auto r = verifiedOrNone(options_.dir / name)) mark = std::max(mark, r->revision);
  return mark;
}

std::vector<CommitRecord> CommitStore::history() const {
  std::vector<CommitRecord> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir / "history", ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() != 12 || n[0] != 'r' || e.path().extension() != ".json") continue;
    CommitRecord r;
    try {
      r = verifyCommittedFile(e.path());
    } catch (const InputError&) {
      r.revision = std::atoi(n.c_str() + 1);
    }
    out.push_back(r);
  }
  std::sort(out.begin(), out.end(),
            [](const CommitRecord& a, const CommitRecord& b) { return a.revision > b.revision; });
  return out;
}

void CommitStore::repair() {
  // Every verified copy, by revision and kind.
  struct Copies {
    std::optional<fs::path> yaml, json;
    CommitRecord yaml_rec, json_rec;
  };
  std::map<int, Copies> copies;
  auto add = [&](const fs::path& p, const std::string& ext) {
    const auto r = verifiedOrNone(p);
    if (!r) return;
    Copies& c = copies[r->revision];
    if (ext == "yaml" && !c.yaml) c.yaml = p, c.yaml_rec = *r;
    if (ext == "json" && !c.json) c.json = p, c.json_rec = *r;
  };
  const auto cur_yaml = verifiedOrNone(options_.dir / kExtrinsicsYaml);
  const auto cur_json = verifiedOrNone(options_.dir / kExtrinsicsJson);
  add(options_.dir / kExtrinsicsYaml, "yaml");
  add(options_.dir / kExtrinsicsJson, "json");
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir / "history", ec)) {
    std::string ext;
    if (revisionOfName(e.path().filename().string(), &ext) >= 0) add(e.path(), ext);
  }
  // The newest revision with both files of one commit (same session and time).
  int chosen = -1;
  for (auto it = copies.rbegin(); it != copies.rend(); ++it) {
    const Copies& c = it->second;
    if (c.yaml && c.json && c.yaml_rec.session_id == c.json_rec.session_id &&
        c.yaml_rec.created == c.json_rec.created) {
      chosen = it->first;
      break;
    }
  }
  if (chosen < 0) {
    if (cur_yaml || cur_json)
      repair_log_.push_back(
          "no complete revision anywhere; the current files are left as they are");
    return;
  }
  const int newest_current =
      std::max(cur_yaml ? cur_yaml->revision : -1, cur_json ? cur_json->revision : -1);
  const bool current_ok =
      cur_yaml && cur_json && cur_yaml->revision == chosen && cur_json->revision == chosen;
  if (!current_ok) {
    if (chosen < newest_current) {
      // The current files hold a newer revision than any complete pair: writing `chosen`
      // would roll the calibration back. Leave them and say so.
      repair_log_.push_back("revision " + std::to_string(newest_current) +
                            " is incomplete (one file damaged, no history copy); left as is, "
                            "not rolled back to revision " +
                            std::to_string(chosen));
      return;
    }
    const Copies& c = copies[chosen];
    // Read both sources before writing either (a source may be the file being replaced).
    const std::string yaml = readAll(*c.yaml), json = readAll(*c.json);
    if (!(cur_yaml && cur_yaml->revision == chosen))
      writeFileAtomically(options_.dir / kExtrinsicsYaml, yaml, options_.mode);
    if (!(cur_json && cur_json->revision == chosen))
      writeFileAtomically(options_.dir / kExtrinsicsJson, json, options_.mode);
    repaired_ = true;
    repair_log_.push_back("finished the interrupted commit of revision " + std::to_string(chosen) +
                          " from its verified copies");
  }
  // The history copy of the revision in use, when damaged or missing.
  for (const char* ext : {"yaml", "json"}) {
    const fs::path h = historyFile(chosen, ext);
    if (verifiedOrNone(h)) continue;
    writeFileAtomically(h, readAll(options_.dir / (std::string("extrinsics.") + ext)),
                        options_.mode);
    repair_log_.push_back("restored " + h.filename().string() + " from the current " +
                          std::string(ext) + " file");
  }
}

CommitRecord CommitStore::commit(const ExtrinsicsSolution& solution,
                                 const std::string& session_id) {
  if (solution.cameras.empty()) throw InputError("commit refused: the solution has no cameras");
  if (!finite(solution)) throw InputError("commit refused: the solution has non-finite values");
  ExtrinsicsMetadata meta;
  meta.session_id = session_id;
  meta.created = utcNowIso8601();
  meta.revision = highWaterMark() + 1;
  // The number is taken before any file of it exists: a crash from here on never lets a later
  // commit reuse it for other content.
  writeFileAtomically(options_.dir / "history" / kHighWaterFile,
                      std::to_string(meta.revision) + "\n", options_.mode);
  const std::string json = committedJson(solution, meta);
  const std::string yaml = committedYaml(solution, meta);
  writeFileAtomically(historyFile(meta.revision, "yaml"), yaml, options_.mode);
  writeFileAtomically(historyFile(meta.revision, "json"), json, options_.mode);
  writeFileAtomically(options_.dir / kExtrinsicsYaml, yaml, options_.mode);
  writeFileAtomically(options_.dir / kExtrinsicsJson, json, options_.mode);
  prune();
  return verifyCommittedJson(json, "committed revision");
}

void CommitStore::prune() {
  // By every history file name (an interrupted pruning may have left one file of a pair).
  std::set<int> revisions;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir / "history", ec)) {
    const int r = revisionOfName(e.path().filename().string());
    if (r >= 0) revisions.insert(r);
  }
  const std::size_t keep = static_cast<std::size_t>(std::max(options_.history, 1));
  const auto cur = currentOrNone();
  std::size_t kept = 0;
  for (auto it = revisions.rbegin(); it != revisions.rend(); ++it) {
    if (kept < keep || (cur && cur->revision == *it)) {
      ++kept;
      continue;
    }
    fs::remove(historyFile(*it, "yaml"), ec);
    fs::remove(historyFile(*it, "json"), ec);
  }
}

}  // namespace spancal::daemon
