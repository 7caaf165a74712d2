#pragma once
// A plausible three-camera extrinsics solution, varied by `k` so successive commits differ, and
// the result record a commit of it writes (recordOf, testRecord).
#include <string>

#include "calib/core/extrinsics.hpp"
#include "calib/core/pose.hpp"
#include "calib/io/result_record.hpp"

namespace spancal::testing {

inline ExtrinsicsSolution testSolution(int k = 0) {
  ExtrinsicsSolution s;
  s.method = "R-joint";
  s.base_camera = "cam1";
  s.sigma0_px = 0.05 + 1e-4 * k;
  s.dof = 1000 + k;
  for (int i = 0; i < 3; ++i) {
    CameraExtrinsics c;
    c.camera = "cam" + std::to_string(i + 1);
    if (i > 0) {
      c.T_base_cam = makePose(Eigen::Vector3d(0, 0.1 * i + 1e-5 * k, 0),
                              Eigen::Vector3d(2340.0 * i + 0.01 * k, 5.0, -3.0));
      // 2″ and 0.05 mm per axis: the camera's 1σ (cameraSigma) is √3 times that.
      c.sigma_rotation_arcsec.setConstant(2.0);
      c.sigma_translation_mm.setConstant(0.05);
      c.covariance.setZero();
      c.covariance.diagonal() << (c.sigma_rotation_arcsec / kRadToArcsec).cwiseAbs2(),
          c.sigma_translation_mm.cwiseAbs2();
    }
    // The intrinsics the extrinsics go with (a commit refuses a solution without them); cam2's
    // as refined by the adjustment.
    c.intrinsics = {1600.0 + i, 1600.5 + i, 640.0, 512.0, 0.0, {-0.1, 0.05, 1e-4, -2e-4, 0.0},
                    1280,       1024};
    c.intrinsics_refined = i == 1;
    c.points = 300;
    c.rms_px = 0.04;
    s.cameras.push_back(c);
    for (int p = 0; p < 6; ++p) s.views.push_back({p, c.camera, 49, 0.04, 0.12});
  }
  return s;
}

// The result record of session `session_id` whose solution is `s`: what a commit writes
// (CommitStore::commit); its inputs are the solution's intrinsics, as given.
inline ResultRecord recordOf(const ExtrinsicsSolution& s, const std::string& session_id) {
  ResultRecord r;
  r.written_by = "spancal test";
  r.created = "2026-01-01T00:00:00Z";
  r.session_id = session_id;
  r.session_fingerprint = "fnv1a64:0000000000000000";
  r.solution = s;
  for (const auto& c : s.cameras) {
    RecordInputCamera in;
    in.name = c.camera;
    in.intrinsics_file = c.camera + ".yaml";
    in.intrinsics = c.intrinsics;
    r.inputs.push_back(in);
  }
  return r;
}

inline ResultRecord testRecord(int k, const std::string& session_id) {
  return recordOf(testSolution(k), session_id);
}

}  // namespace spancal::testing
