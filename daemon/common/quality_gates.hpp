#pragma once
// Quality gates: whether a solved calibration is good enough to replace the committed one.
// Pure: the solution, the coverage and the leave-one-out spread in, pass/fail with every
// failing gate named (value and limit) out.
#include <map>
#include <string>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "daemon/common/session_plan.hpp"

namespace spancal::daemon {

// What the solver worker measures beside the solution.
struct SolveDiagnostics {
  // Largest change of any camera's T_base_cam when one placement is left out (0 when not run).
  double leave_one_out_arcsec = 0;
  double leave_one_out_mm = 0;
  bool leave_one_out_run = false;
  // The method's model-fit gate (method R's rod gate): a session the model does not explain is
  // refused, naming what stands out.
  bool model_fit_checked{false};
  bool model_fit_pass{true};
  std::string model_fit_message{};
};

struct GateCheck {
  std::string gate;     // "max_rms_px", …
  std::string subject;  // "fit", camera name
  double value = 0, limit = 0;
  bool pass = true;
};

struct GateReport {
  bool pass = true;
  std::vector<GateCheck> checks;
  std::vector<std::string> failures;  // one readable line per failing check
};

// views_per_camera: accepted views of each configured camera (a camera absent from the map
// has none).
GateReport evaluateGates(const QualityGates& gates, const ExtrinsicsSolution& solution,
                         const std::map<std::string, int>& views_per_camera,
                         const std::vector<std::string>& cameras, const SolveDiagnostics& diag);

}  // namespace spancal::daemon
