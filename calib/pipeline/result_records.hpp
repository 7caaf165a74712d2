#pragma once
// A solved session as its result record (calib/io/result_record.hpp): every figure the report
// shows, computed once here with the inputs as the solve left them — residuals with the refined
// intrinsics and target scale (and rod offsets), the reverse calculation or distance check with
// them, leave-one-out and the model-fit gate. Built by CalibrationMethod::calibrate().
#include <string>
#include <vector>

#include "calib/io/result_record.hpp"
#include "calib/io/session.hpp"
#include "calib/line/line_types.hpp"
#include "calib/optim/observation.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/rod_pipeline.hpp"

namespace spancal {

// `leave_one_out`: as requested (the result says whether it ran); `model`: the centre model
// the solve used.
ResultRecord rodResultRecord(const Session& session, const RodPipelineResult& result,
                             bool leave_one_out, CentreModel model);
ResultRecord lineResultRecord(const Session& session, const LinePipelineResult& result,
                              bool leave_one_out);

// Method L's distance check, when no point is measured by two cameras: each camera's bar image
// is completed (the paper's eq. 1) this many points beyond the ones it saw.
inline constexpr int kBarCompletionPoints = 4;

// Method L views completed by the 1-D projective map through each view's own points (the
// paper's eq. 1) to `extend` points beyond its first and last; `added` counts the new points.
std::vector<TargetView> completedBarViews(const BarTarget& target,
                                          const std::vector<NamedCamera>& cameras,
                                          const std::vector<TargetView>& views, int extend,
                                          int* added = nullptr);

}  // namespace spancal
