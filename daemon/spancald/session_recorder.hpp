#pragma once
// Records a session in the session format (docs/session-format.md) as it runs: the images of
// accepted shots, session.json, the intrinsics, events.jsonl (one JSON line per event, with
// time) and result.json at the end; keeps the newest `keep` sessions.
#include <filesystem>
#include <map>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calib/io/session.hpp"
#include "calib/pipeline/session_detection.hpp"
#include "daemon/common/config.hpp"

namespace spancal::daemon {

class SessionRecorder {
 public:
  SessionRecorder(const DaemonConfig& config, std::string id);
  const std::filesystem::path& dir() const { return dir_; }
  const std::string& id() const { return id_; }

  void event(const nlohmann::json& e);  // appended to events.jsonl with the time
  // `detection`: what the detector found in `image`, handed to the solve with the session.
  // `free_view` >= 0: the plan step is that free view (issue 24), recorded in session.json's
  // free_views (images/fNNN_<camera>.png), not as a placement.
  void keep(int placement, int shot, const std::string& group, const std::string& camera,
            const cv::Mat& image, ViewDetection detection, int free_view = -1);
  void discard(int placement, int shot);
  // Writes the images and session.json of the shots kept so far; returns the session.
  Session write();
  // The kept views' detections, one per view of the session write() returns, in its order.
  SessionDetections detections() const;
  void result(const nlohmann::json& r);  // result.json

 private:
  const DaemonConfig& config_;
  std::string id_;
  std::filesystem::path dir_;
  struct View {
    std::string group;
    cv::Mat image;
    ViewDetection detection;
    int free_view = -1;
  };
  // The free views kept, by number: (placement, shot, camera) keys of views_.
  std::map<int, std::tuple<int, int, std::string>> freeViewKeys() const;
  std::map<std::tuple<int, int, std::string>, View> views_;  // (placement, shot, camera)
};

// The file a SessionRecorder puts in every session folder it creates. Pruning removes only
// folders that carry it: whatever else lives under sessions.dir is never touched.
inline constexpr const char* kSessionMarker = ".spancald-session";

// Removes the oldest session folders beyond `keep` (by name: ids sort by time), counting and
// removing only folders that this service created (named like a session id and holding
// kSessionMarker) and never one that holds `protect` (the output folder). Returns how many
// were removed.
int pruneSessions(const std::filesystem::path& dir, int keep,
                  const std::filesystem::path& protect = {});

// "20261212T130501Z" plus a suffix when that id exists already.
std::string newSessionId(const std::filesystem::path& sessions_dir);

}  // namespace spancal::daemon
