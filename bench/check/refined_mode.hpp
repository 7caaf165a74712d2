#pragma once
// study_check's --intrinsics-off mode (issue 19; docs/check.md, "After a calibration that
// refined the intrinsics"): each rendered rig is calibrated twice — with its exact intrinsics
// and no tolerances, and with intrinsics files drawn from their stated 1σ
// (bench/support/drawn_inputs.hpp, method R's set) and `intrinsics_sigma` stated, so that the
// solve refines them — then checked, unmoved, one placement at a time with the rig's own files,
// as the service does (checkIntrinsics, check_inputs.hpp). Printed per way of checking: false
// alarms at α, mean d² against χ²(6)'s 6, a moved camera named, the smallest movement detected.
#include <string>

#include "bench/support/rig_check_study.hpp"

namespace spancal::study {

struct RefinedStudyOptions : RigStudyOptions {
  int cameras = 3;
  int calibration_placements = 8;
  std::string cache;                        // detections kept per rig (drawn_inputs.hpp)
  double move_arcsec = 10, move_mm = 0.05;  // the moved camera's move: about y, along x
  double alpha = 0.001;
};

// 0, or 1 after printing why the study failed.
int runRefinedStudy(const RefinedStudyOptions& options);

}  // namespace spancal::study
