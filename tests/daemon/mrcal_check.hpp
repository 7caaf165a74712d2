#pragma once
// python3-mrcal (Debian's, a test-only dependency: docs/dependencies.md) on a committed
// .cameramodel: loads it, maps points from the reference (base) frame into the camera with its
// rt_cam_ref and projects them with mrcal.project. The Debian interpreter is used: the module
// is installed for it, not for whatever `python3` comes first on PATH.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace spancal::testing {

struct MrcalProjection {
  bool available = false;  // false: python3-mrcal is not installed (`error` says what failed)
  std::string error, lensmodel;
  std::vector<double> intrinsics, rt_cam_ref;
  int width = 0, height = 0;
  std::vector<Eigen::Vector2d> px;
};

inline const char* mrcalPython() {
  return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

// Under CI=true a missing python3-mrcal fails the calling test; elsewhere it is skipped.
inline bool requireMrcal(const MrcalProjection& m) {
  if (m.available) return true;
  const char* ci = std::getenv("CI");
  if (ci && std::string(ci) == "true")
    ADD_FAILURE() << "python3-mrcal is needed (apt-get install python3-mrcal): " << m.error;
  return false;
}

inline MrcalProjection mrcalProject(const std::filesystem::path& model,
                                    const std::vector<Eigen::Vector3d>& p_ref,
                                    const std::filesystem::path& work) {
  MrcalProjection out;
  const auto script = work / "mrcal_project.py", points = work / "points.txt",
             result = work / "mrcal_out.txt";
  std::ofstream(script) << R"(import sys
try:
    import mrcal, numpy as np
except ImportError as e:
    print('NO-MRCAL', e)
    sys.exit(3)
m = mrcal.cameramodel(sys.argv[1])
lens, intr = m.intrinsics()
rt = m.extrinsics_rt_fromref()
p = np.loadtxt(sys.argv[2]).reshape(-1, 3)
q = mrcal.project(mrcal.transform_point_rt(rt, p), lens, intr)
print(lens)
print(' '.join('%.17g' % x for x in intr))
print(' '.join('%.17g' % x for x in rt))
print(*m.imagersize())
for x in q:
    print('%.17g %.17g' % (x[0], x[1]))
)";
  {
    std::ofstream pts(points);
    pts.precision(17);
    for (const auto& p : p_ref) pts << p.x() << " " << p.y() << " " << p.z() << "\n";
  }
  const std::string cmd = std::string(mrcalPython()) + " '" + script.string() + "' '" +
                          model.string() + "' '" + points.string() + "' > '" + result.string() +
                          "' 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(result);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (rc != 0) {
    out.error = "exit " + std::to_string(rc) + ": " + text;
    if (text.rfind("NO-MRCAL", 0) != 0)
      ADD_FAILURE() << "mrcal could not load " << model << ": " << text;
    return out;
  }
  out.available = true;
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, out.lensmodel);
  auto numbers = [&](std::vector<double>& v) {
    std::getline(lines, line);
    std::istringstream ls(line);
    for (double x; ls >> x;) v.push_back(x);
  };
  numbers(out.intrinsics);
  numbers(out.rt_cam_ref);
  lines >> out.width >> out.height;
  for (double u, v; lines >> u >> v;) out.px.emplace_back(u, v);
  return out;
}

}  // namespace spancal::testing
