#pragma once
// Rendered free views (issue 24) added to a session on disk: the plate where freeViewPoses()
// puts it for the camera, rendered with the session's intrinsics as the truth, written as
// images/fNNN_<camera>.png and listed in the session's free_views (session.json saved again).
#include <cstdio>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/intrinsics/free_view_poses.hpp"
#include "calib/io/session.hpp"
#include "calib/render/render.hpp"

namespace spancal::testing {

// `n` views of `camera` (rendered with `truth`, default the session's own intrinsics); noise
// seeds from ro.seed and the view's number. Returns the poses rendered.
inline std::vector<Pose> addRenderedFreeViews(Session& s, const std::string& camera, int n,
                                              RenderOptions ro,
                                              const CameraIntrinsics* truth = nullptr,
                                              std::uint64_t pose_seed = 1) {
  const CameraIntrinsics& K = truth ? *truth : s.camera(camera).intrinsics;
  const CircleGridTarget target(s.grid);
  const PlanarScene scene = sceneFromCircleGrid(target);
  FreeViewPoseOptions po;
  po.seed = pose_seed;
  const std::vector<Pose> poses = freeViewPoses(K, target, n, po);
  const std::uint64_t seed = ro.seed;
  std::filesystem::create_directories(s.dir / "images");
  for (const Pose& T : poses) {
    const std::size_t index = s.free_views.size();
    char name[96];
    std::snprintf(name, sizeof name, "images/f%03zu_%s.png", index, camera.c_str());
    ro.seed = seed * 7919u + index;
    if (!cv::imwrite((s.dir / name).string(), render(K, T, scene, ro)))
      throw InputError((s.dir / name).string() + ": cannot write the image");
    s.free_views.push_back({camera, name});
  }
  saveSession(s);
  return poses;
}

}  // namespace spancal::testing
