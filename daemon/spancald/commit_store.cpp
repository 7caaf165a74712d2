#include "daemon/spancald/commit_store.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

constexpr const char* kChecksumKey = "checksum";
constexpr std::string_view kYamlChecksumLine = "checksum: \"";

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string() + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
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
  // Newest history revision whose two files are both complete.
  for (const CommitRecord& h : history()) {
    if (h.checksum.empty()) continue;
    try {
      verifyCommittedFile(historyFile(h.revision, "yaml"));
    } catch (const InputError&) {
      continue;
    }
    auto revisionOf = [&](const char* name) {
      try {
        return verifyCommittedFile(options_.dir / name).revision;
      } catch (const InputError&) {
        return -1;
      }
    };
    if (revisionOf(kExtrinsicsYaml) == h.revision && revisionOf(kExtrinsicsJson) == h.revision)
      return;
    // The commit of h was interrupted after its history copy: finish it.
    writeFileAtomically(options_.dir / kExtrinsicsYaml, readAll(historyFile(h.revision, "yaml")),
                        options_.mode);
    writeFileAtomically(options_.dir / kExtrinsicsJson, readAll(historyFile(h.revision, "json")),
                        options_.mode);
    repaired_ = true;
    return;
  }
}

CommitRecord CommitStore::commit(const ExtrinsicsSolution& solution,
                                 const std::string& session_id) {
  if (solution.cameras.empty()) throw InputError("commit refused: the solution has no cameras");
  if (!finite(solution)) throw InputError("commit refused: the solution has non-finite values");
  int revision = 0;
  const auto hist = history();
  if (!hist.empty()) revision = hist.front().revision;
  if (const auto cur = current()) revision = std::max(revision, cur->revision);
  ExtrinsicsMetadata meta;
  meta.session_id = session_id;
  meta.created = utcNowIso8601();
  meta.revision = revision + 1;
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
  const auto hist = history();
  for (std::size_t i = static_cast<std::size_t>(std::max(options_.history, 1)); i < hist.size();
       ++i) {
    std::error_code ec;
    fs::remove(historyFile(hist[i].revision, "json"), ec);
    fs::remove(historyFile(hist[i].revision, "yaml"), ec);
  }
}

}  // namespace spancal::daemon
