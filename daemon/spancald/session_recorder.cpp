#include "daemon/spancald/session_recorder.hpp"

#include <chrono>
#include <ctime>
#include <fstream>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/extrinsics_file.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

SessionRecorder::SessionRecorder(const DaemonConfig& config, std::string id)
    : config_(config), id_(std::move(id)), dir_(config.sessions.dir / id_) {
  std::error_code ec;
  fs::create_directories(dir_ / "images", ec);
  if (ec) throw InputError(dir_.string() + ": cannot create the session folder: " + ec.message());
  writeFileAtomically(
      dir_ / kSessionMarker,
      "spancald session " + id_ + " (removed by spancald after sessions.keep newer ones)\n", 0640);
}

void SessionRecorder::event(const nlohmann::json& e) {
  nlohmann::json line = e;
  line["time"] = utcNowIso8601();
  std::ofstream(dir_ / "events.jsonl", std::ios::app) << line.dump() << "\n";
}

namespace {

// A kept view's image file, relative to the session folder: pNNN_<camera>.png of a placement,
// fNNN_<camera>.png of a free view.
fs::path imageOf(int placement, const std::string& camera, int free_view = -1) {
  char name[64];
  if (free_view >= 0)
    std::snprintf(name, sizeof name, "f%03d_%s.png", free_view, camera.c_str());
  else
    std::snprintf(name, sizeof name, "p%03d_%s.png", placement, camera.c_str());
  return fs::path("images") / name;
}

}  // namespace

void SessionRecorder::keep(int placement, int shot, const std::string& group,
                           const std::string& camera, const cv::Mat& image, ViewDetection detection,
                           int free_view) {
  views_[{placement, shot, camera}] = {group, image, std::move(detection), free_view};
}

std::map<int, std::tuple<int, int, std::string>> SessionRecorder::freeViewKeys() const {
  std::map<int, std::tuple<int, int, std::string>> keys;
  for (const auto& [key, view] : views_)
    if (view.free_view >= 0) keys[view.free_view] = key;
  return keys;
}

SessionDetections SessionRecorder::detections() const {
  // write() groups the views by placement in this (ordered) map's order, then lists the free
  // views by number: the same order here (the session's, detectSession's).
  SessionDetections out;
  for (const auto& [key, view] : views_) {
    const auto& [placement, shot, camera] = key;
    if (view.free_view < 0)
      out.push_back(
          {placement, camera, view.group, imageOf(placement, camera).string(), view.detection, -1});
  }
  for (const auto& [index, key] : freeViewKeys()) {
    const View& view = views_.at(key);
    const std::string& camera = std::get<2>(key);
    out.push_back({-1, camera, "", imageOf(0, camera, index).string(), view.detection, index});
  }
  return out;
}

void SessionRecorder::discard(int placement, int shot) {
  for (auto it = views_.begin(); it != views_.end();) {
    if (std::get<0>(it->first) == placement && std::get<1>(it->first) == shot)
      it = views_.erase(it);
    else
      ++it;
  }
}

Session SessionRecorder::write() {
  Session s;
  s.dir = dir_;
  s.id = id_;
  s.created = utcNowIso8601();
  s.method = config_.method;
  s.base_camera = config_.baseCamera().name;
  for (const auto& c : config_.cameras)
    s.cameras.push_back(
        {c.name, fs::path("cameras") / (c.name + ".yaml"), c.intrinsics, c.intrinsics_covariance});
  s.grid = config_.grid;
  s.rod = config_.rod;
  s.bar = config_.bar;
  s.tolerances = config_.tolerances;
  std::map<int, SessionPlacement> placements;
  for (const auto& [key, view] : views_) {
    const auto& [placement, shot, camera] = key;
    const fs::path rel = imageOf(placement, camera, view.free_view);
    if (!cv::imwrite((dir_ / rel).string(), view.image))
      throw InputError((dir_ / rel).string() + ": cannot write the image");
    if (view.free_view >= 0) continue;  // listed below, by number
    auto& p = placements[placement];
    p.index = placement;
    p.views.push_back({camera, view.group, rel});
  }
  for (auto& [k, p] : placements) s.placements.push_back(p);
  for (const auto& [index, key] : freeViewKeys())
    s.free_views.push_back({std::get<2>(key), imageOf(0, std::get<2>(key), index)});
  saveSession(s);
  return s;
}

void SessionRecorder::result(const nlohmann::json& r) {
  writeFileAtomically(dir_ / "result.json", r.dump(2) + "\n", 0640);
}

namespace {

// "20261212T130501Z" or "20261212T130501Z-3", as newSessionId() makes them.
bool looksLikeSessionId(const std::string& n) {
  if (n.size() < 16 || n[8] != 'T' || n[15] != 'Z') return false;
  for (std::size_t i = 0; i < 15; ++i)
    if (i != 8 && (n[i] < '0' || n[i] > '9')) return false;
  if (n.size() == 16) return true;
  if (n[16] != '-' || n.size() == 17) return false;
  for (std::size_t i = 17; i < n.size(); ++i)
    if (n[i] < '0' || n[i] > '9') return false;
  return true;
}

bool inside(const fs::path& child, const fs::path& parent) {
  auto c = child.begin();
  for (auto p = parent.begin(); p != parent.end(); ++p, ++c)
    if (c == child.end() || *p != *c) return false;
  return true;
}

}  // namespace

int pruneSessions(const fs::path& dir, int keep, const fs::path& protect) {
  std::error_code ec;
  const fs::path guarded = protect.empty() ? fs::path() : fs::weakly_canonical(protect, ec);
  std::set<fs::path> sessions;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::error_code e2;
    if (!e.is_directory(e2) || e.is_symlink(e2)) continue;
    if (!looksLikeSessionId(e.path().filename().string())) continue;
    if (!fs::is_regular_file(e.path() / kSessionMarker, e2)) continue;
    if (!guarded.empty() && inside(guarded, fs::weakly_canonical(e.path(), e2))) continue;
    sessions.insert(e.path());
  }
  int removed = 0;
  while (static_cast<int>(sessions.size()) > keep) {
    fs::remove_all(*sessions.begin(), ec);
    sessions.erase(sessions.begin());
    ++removed;
  }
  return removed;
}

std::string newSessionId(const fs::path& sessions_dir) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  std::string id = buf;
  for (int k = 2; fs::exists(sessions_dir / id); ++k)
    id = std::string(buf) + "-" + std::to_string(k);
  return id;
}

}  // namespace spancal::daemon
