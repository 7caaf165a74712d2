#include "calib/sim/session_mistakes.hpp"

#include <algorithm>

#include "calib/core/error.hpp"

namespace spancal {

Session copyForMistake(const std::filesystem::path& dir, const std::string& name,
                       const SessionTolerances& tolerances) {
  const auto out = dir / name;
  std::filesystem::remove_all(out);
  std::filesystem::copy(dir / "base", out, std::filesystem::copy_options::recursive);
  Session s = loadSession(out);
  s.tolerances = tolerances;
  return s;
}

namespace {

SessionCamera& mistakeCamera(Session& s, const std::string& name) {
  const int k = s.cameraIndex(name);
  if (k < 0) throw InputError("input mistake: unknown camera " + name);
  return s.cameras[static_cast<size_t>(k)];
}

SessionView& mistakeView(Session& s, int placement, const std::string& camera) {
  auto& views = s.placements.at(static_cast<size_t>(placement)).views;
  const auto it = std::find_if(views.begin(), views.end(),
                               [&](const SessionView& v) { return v.camera == camera; });
  if (it == views.end()) throw InputError("input mistake: no view of " + camera);
  return *it;
}

}  // namespace

void makeSharedMistake(Session& s, SharedMistake m, const MistakeSite& site) {
  const auto& [a, b] = site.swap;
  if (m == SharedMistake::SwappedIntrinsics) {
    // saveSession writes each camera's intrinsics into its own file: exchanging the values is
    // exchanging the files.
    std::swap(mistakeCamera(s, a).intrinsics, mistakeCamera(s, b).intrinsics);
  } else if (m == SharedMistake::SwappedImages) {
    std::swap(mistakeView(s, site.swap_placement, a).image,
              mistakeView(s, site.swap_placement, b).image);
  } else if (m == SharedMistake::FocalLength) {
    CameraIntrinsics& K = mistakeCamera(s, site.focal_camera).intrinsics;
    K.fx *= site.focal_factor, K.fy *= site.focal_factor;
  }
}

std::optional<bool> sharedNamedRight(const ModelFitGate& g, SharedMistake m,
                                     const MistakeSite& site, std::string* why) {
  if (m == SharedMistake::Own) return std::nullopt;
  const auto& [a, b] = site.swap;
  std::string want;
  if (m == SharedMistake::None) {
    if (!g.pass && why) *why = "refused a correct session";
    return g.pass;
  }
  if (m == SharedMistake::SwappedIntrinsics) want = intrinsicsSwapFit(a, b, "").finding.what;
  if (m == SharedMistake::SwappedImages)
    want = imageSwapFit(a, b, site.swap_placement, "").finding.what;
  if (m == SharedMistake::FocalLength) want = "camera " + site.focal_camera;
  if (g.pass || g.findings.empty()) {
    if (why) *why = "passed";
    return false;
  }
  const GateFinding& f = g.findings.front();
  const bool ok = f.what == want && (m != SharedMistake::FocalLength ||
                                     f.detail.find("focal length") != std::string::npos);
  if (!ok && why) *why = "named " + f.what;
  return ok;
}

}  // namespace spancal
