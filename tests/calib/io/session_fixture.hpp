#pragma once
// A small valid method R session on disk (two cameras, one placement, tiny images), for tests
// that break it one way at a time.
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "calib/io/session.hpp"

namespace spancal::testing {

inline Session smallRodSession(const std::filesystem::path& dir) {
  Session s;
  s.dir = dir;
  s.id = "limits";
  s.created = "2026-12-12T12:00:00Z";
  s.method = Method::R;
  for (const char* name : {"cam1", "cam2"}) {
    SessionCamera c;
    c.name = name;
    c.intrinsics_file = std::string("cameras/") + name + ".yaml";
    c.intrinsics.fx = c.intrinsics.fy = 1601;
    c.intrinsics.cx = 32;
    c.intrinsics.cy = 24;
    c.intrinsics.width = 64;
    c.intrinsics.height = 48;
    s.cameras.push_back(c);
  }
  s.base_camera = "cam1";
  s.rod.groups = {{"A", 0, {"cam1"}}, {"B", 2340, {"cam2"}}};
  s.placements.push_back(
      {0, {{"cam1", "A", "images/p000_cam1.png"}, {"cam2", "B", "images/p000_cam2.png"}}});
  saveSession(s);
  std::filesystem::create_directories(dir / "images");
  for (const char* name : {"cam1", "cam2"})
    cv::imwrite((dir / "images" / (std::string("p000_") + name + ".png")).string(),
                cv::Mat(48, 64, CV_8UC1, cv::Scalar(40)));
  return s;
}

}  // namespace spancal::testing
