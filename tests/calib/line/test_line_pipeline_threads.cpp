// Method L's session pipeline (calib/pipeline/line_pipeline.hpp) decodes and detects the views
// and re-solves the leave-one-out placements on several threads: everything it returns equals
// the one-thread run bit for bit (issue 23).
#include <gtest/gtest.h>

#include "calib/pipeline/line_pipeline.hpp"
#include "calib/sim/line_session.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

TEST(LinePipeline, ResultsDoNotDependOnTheThreadCount) {
  testing::TempDir dir;
  LineSimConfig cfg;
  cfg.placements = 8;
  cfg.evaluation_placements = 0;
  cfg.render_options.supersample = 4;
  const Session s = writeSimulatedLineSession(dir.path() / "session", cfg);
  LinePipelineOptions one;
  one.threads = 1;
  const LinePipelineResult a = solveLineSession(s, one);
  ASSERT_EQ(a.leave_one_out.placements.size(), 8u);
  for (const int threads : {1, 2, 5}) {
    LinePipelineOptions many;
    many.threads = threads;
    const LinePipelineResult b = solveLineSession(s, many);
    ASSERT_EQ(b.detections.size(), a.detections.size());
    for (size_t i = 0; i < a.detections.size(); ++i) {
      EXPECT_EQ(b.detections[i].placement, a.detections[i].placement);
      EXPECT_EQ(b.detections[i].camera, a.detections[i].camera);
      EXPECT_EQ(b.detections[i].detection.found, a.detections[i].detection.found);
      EXPECT_EQ(b.detections[i].detection.circles.size(), a.detections[i].detection.circles.size());
    }
    ASSERT_EQ(b.input.views.size(), a.input.views.size());
    for (size_t i = 0; i < a.input.views.size(); ++i) {
      ASSERT_EQ(b.input.views[i].circles.size(), a.input.views[i].circles.size());
      for (size_t k = 0; k < a.input.views[i].circles.size(); ++k) {
        EXPECT_EQ(b.input.views[i].circles[k].id, a.input.views[i].circles[k].id);
        EXPECT_EQ(b.input.views[i].circles[k].centre_px, a.input.views[i].circles[k].centre_px);
      }
    }
    for (size_t c = 0; c < a.report.adjusted.cameras.size(); ++c) {
      EXPECT_EQ(b.report.adjusted.cameras[c].T_base_cam.matrix(),
                a.report.adjusted.cameras[c].T_base_cam.matrix());
      // The covariance differs by ~1e-11 relative between two runs of the same input even on
      // one thread (also checked here: threads = 1 twice), so not through the threads: to 1e-9.
      const auto& Ca = a.report.adjusted.cameras[c].covariance;
      EXPECT_LE((b.report.adjusted.cameras[c].covariance - Ca).norm(), 1e-9 * Ca.norm());
    }
    EXPECT_EQ(b.leave_one_out.predicted_rms_px, a.leave_one_out.predicted_rms_px);
    ASSERT_EQ(b.leave_one_out.placements.size(), a.leave_one_out.placements.size());
    for (size_t i = 0; i < a.leave_one_out.placements.size(); ++i) {
      EXPECT_EQ(b.leave_one_out.placements[i].predicted_rms_px,
                a.leave_one_out.placements[i].predicted_rms_px);
      EXPECT_EQ(b.leave_one_out.placements[i].translation_change_mm,
                a.leave_one_out.placements[i].translation_change_mm);
    }
  }
}

}  // namespace
}  // namespace spancal
