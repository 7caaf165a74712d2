// The calibration report rendered for small simulated sessions of both methods and checked as
// a reader would rely on it: the HTML is well-formed (strict XML parse), every plot and image is
// present and non-empty, and the numbers shown are the solve result's.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "calib/controller/calibration_method.hpp"
#include "calib/pipeline/result_records.hpp"
#include "calib/report/html_report.hpp"
#include "calib/report/report_builder.hpp"
#include "calib/report/svg.hpp"
#include "calib/sim/line_session.hpp"
#include "calib/sim/rod_session.hpp"
#include "spancal_version.hpp"
#include "support/temp_dir.hpp"
#include "xhtml_check.hpp"

namespace spancal::report {
namespace {

std::vector<unsigned char> unbase64(const std::string& s) {
  std::vector<unsigned char> out;
  unsigned v = 0;
  int bits = 0;
  for (const char c : s) {
    int d = -1;
    if (c >= 'A' && c <= 'Z')
      d = c - 'A';
    else if (c >= 'a' && c <= 'z')
      d = c - 'a' + 26;
    else if (c >= '0' && c <= '9')
      d = c - '0' + 52;
    else if (c == '+')
      d = 62;
    else if (c == '/')
      d = 63;
    if (d < 0) continue;
    v = (v << 6) | unsigned(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((v >> bits) & 0xff));
    }
  }
  return out;
}

double value(const testing::XmlDoc& d, const std::string& key) {
  const std::string s = d.key(key);
  EXPECT_FALSE(s.empty()) << "no element with data-key " << key;
  return s.empty() ? -1 : std::stod(s);
}

// Every plot is an SVG with drawing in it; every embedded image decodes to a real picture.
void expectPlotsAndImages(const testing::XmlDoc& d, const CalibrationReport& r) {
  std::vector<std::string> ids = {"rig-top", "rig-side", "placements"};
  for (const auto& c : r.cameras)
    for (const char* k : {"scatter-", "histogram-", "vectors-", "coverage-"})
      ids.push_back(k + c.name);
  EXPECT_EQ(d.number("count(//s:svg)"), double(ids.size()));
  for (const auto& id : ids) {
    EXPECT_EQ(d.number("count(//s:svg[@id='" + id + "'])"), 1) << id;
    EXPECT_GT(d.number("count(//s:svg[@id='" + id + "']//*)"), 20) << id << " is (nearly) empty";
    EXPECT_GT(d.number("count(//s:svg[@id='" + id + "']//s:text)"), 3) << id << " has no labels";
  }
  const auto hrefs = d.strings("//s:image/@href");
  EXPECT_EQ(hrefs.size(), r.cameras.size());
  for (const auto& h : hrefs) {
    const std::string prefix = "data:image/png;base64,";
    ASSERT_EQ(h.rfind(prefix, 0), 0u);
    const cv::Mat img = cv::imdecode(unbase64(h.substr(prefix.size())), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, 360);
    cv::Scalar mean, sd;
    cv::meanStdDev(img, mean, sd);
    EXPECT_GT(sd[0], 5) << "the embedded image is blank";
  }
}

void expectSolutionNumbers(const testing::XmlDoc& d, const CalibrationReport& r,
                           const ExtrinsicsSolution& sol, size_t placements) {
  EXPECT_EQ(value(d, "placements_used"), double(placements));
  EXPECT_EQ(value(d, "placements_rejected"), 0);
  EXPECT_EQ(value(d, "views_refused"), 0);
  EXPECT_NEAR(value(d, "sigma0_px"), sol.sigma0_px, 5e-5);
  EXPECT_EQ(value(d, "dof"), sol.dof);
  for (const auto& c : sol.cameras) {
    EXPECT_NEAR(value(d, "camera." + c.camera + ".rms_px"), c.rms_px, 5e-5) << c.camera;
    EXPECT_EQ(value(d, "camera." + c.camera + ".points"), c.points);
    const CameraSection* s = r.camera(c.camera);
    ASSERT_NE(s, nullptr);
    // The report recomputes every residual from the solution: it must agree with the solver.
    EXPECT_EQ(static_cast<int>(s->residuals.size()), c.points) << c.camera;
    EXPECT_NEAR(s->rms_px, c.rms_px, 1e-6 + 1e-4 * c.rms_px) << c.camera;
    EXPECT_NEAR(value(d, "camera." + c.camera + ".residual_rms_px"), c.rms_px, 5e-5);
    const Eigen::Vector3d t = c.T_base_cam.translation();
    EXPECT_EQ(d.key("camera." + c.camera + ".t_mm"),
              num(t.x(), 3) + ", " + num(t.y(), 3) + ", " + num(t.z(), 3));
    EXPECT_EQ(d.key("camera." + c.camera + ".sigma_r_arcsec"),
              num(c.sigma_rotation_arcsec.x(), 2) + ", " + num(c.sigma_rotation_arcsec.y(), 2) +
                  ", " + num(c.sigma_rotation_arcsec.z(), 2));
  }
  double ss = 0;
  int n = 0;
  for (const auto& c : sol.cameras) {
    ss += c.rms_px * c.rms_px * c.points;
    n += c.points;
  }
  EXPECT_NEAR(value(d, "fit_rms_px"), std::sqrt(ss / n), 5e-5);
}

TEST(Report, MethodRSessionRendersAndShowsTheSolveResult) {
  testing::TempDir dir;
  RodSimOptions so;
  so.placements = 2;
  so.seed = 5;
  RenderOptions ro;
  ro.supersample = 8;
  ro.noise_sigma = 1.0;
  ro.blur_sigma_px = 0.8;
  writeSimulatedRodSession(dir.path() / "s", simulateRodRig(so), ro);
  const Session s = loadSession(dir.path() / "s");
  const RodPipelineResult res = solveRodSession(s);
  const ResultRecord rec = rodResultRecord(s, res, true, CentreModel::AreaCentroid);
  CalibrationReport r = buildReport(s, rec);
  ASSERT_TRUE(r.loo_run);
  // Gates as a caller fills them: one passing, one failing.
  r.gates.push_back({"max_rms_px", "fit", r.fit_rms_px, 0.5, true, true, " px"});
  r.gates.push_back({"min_views_per_camera", "cam2", 2, 3, false, false, ""});
  // A previous calibration with cam2 1 mm and 10 arcsec away.
  ExtrinsicsSolution prev = res.joint.extrinsics;
  prev.cameras[1].T_base_cam.translation() += Eigen::Vector3d(0.6, 0.8, 0);
  prev.cameras[1].T_base_cam.linear() =
      prev.cameras[1].T_base_cam.linear() *
      Eigen::AngleAxisd(10 / kRadToArcsec, Eigen::Vector3d::UnitY()).toRotationMatrix();
  r.previous =
      diffExtrinsics(prev, {"old", "2026-01-01T00:00:00Z", 7}, "old.json", res.joint.extrinsics);
  const std::string html = renderHtml(r);
  const testing::XmlDoc d(html);
  ASSERT_TRUE(d.ok()) << d.error();
  expectPlotsAndImages(d, r);
  expectSolutionNumbers(d, r, res.joint.extrinsics, 2);
  EXPECT_EQ(d.key("verdict"), "FAIL");
  EXPECT_EQ(d.key("gate.max_rms_px.fit.pass"), "pass");
  EXPECT_EQ(d.key("gate.min_views_per_camera.cam2.pass"), "FAIL");
  EXPECT_NEAR(value(d, "diff.cam2.mm"), 1.0, 1e-4);
  EXPECT_NEAR(value(d, "diff.cam2.arcsec"), 10.0, 0.01);
  EXPECT_NEAR(value(d, "diff.cam1.mm"), 0.0, 1e-9);
  // "1σ now" is the camera's 1σ (cameraSigma, docs/conventions.md), not its largest axis.
  ASSERT_EQ(r.previous->cameras.size(), 2u);
  EXPECT_EQ(r.previous->cameras[1].sigma_translation_mm,
            cameraSigma(res.joint.extrinsics.cameras[1]).translation_mm);
  EXPECT_EQ(r.previous->cameras[1].sigma_rotation_arcsec,
            cameraSigma(res.joint.extrinsics.cameras[1]).rotation_arcsec);
  EXPECT_NEAR(value(d, "loo_rms_px"), res.leave_one_out.prediction_rms_px, 5e-5);
  EXPECT_NEAR(value(d, "loo_max_shift_mm"), res.leave_one_out.max_shift_mm, 5e-5);
  // The reverse calculation: one row per placement, headline shown.
  EXPECT_EQ(r.method_check.rows.size(), res.reverse.size());
  EXPECT_NE(d.key("check.headline").find("rms deviation"), std::string::npos);
  EXPECT_EQ(d.key("committed_revision"), "none in the session directory");
  EXPECT_EQ(d.key("written_by"), std::string("spancal ") + kVersion);
  // Placements are numbered from 1 in the report, as in every message.
  EXPECT_EQ(d.key("placement.1.guidance"), "good");  // the first placement has nothing to repeat
  EXPECT_FALSE(d.key("placement.2.guidance").empty());
  EXPECT_TRUE(d.key("placement.0.guidance").empty());
  for (const auto& p : r.placements)
    for (const auto& v : p.views)
      EXPECT_NEAR(
          value(d, "placement." + std::to_string(p.placement + 1) + "." + v.camera + ".rms_px"),
          v.rms_px, 5e-5);
  // A committed file in the session directory is reported with its revision.
  writeExtrinsics(s.dir, res.joint.extrinsics, {s.id, "2026-12-12T00:00:00Z", 4});
  const testing::XmlDoc d2(renderHtml(buildReport(s, rec, {false, 360, {}})));
  ASSERT_TRUE(d2.ok()) << d2.error();
  EXPECT_EQ(d2.key("committed_revision"), "revision 4");
  EXPECT_EQ(d2.number("count(//s:image)"), 0);  // images off
}

TEST(Report, TheCheckCatchesABrokenReportAndEscapesNames) {
  CalibrationReport r;
  r.session_id = "a<b & \"c\"";
  r.cameras.push_back({});
  r.cameras[0].name = "cam<1>";
  r.cameras[0].intrinsics.width = 640;
  r.cameras[0].intrinsics.height = 480;
  r.cameras[0].intrinsics.fx = r.cameras[0].intrinsics.fy = 500;
  r.cameras[0].intrinsics.cx = 320;
  r.cameras[0].intrinsics.cy = 240;
  std::string html = renderHtml(r);
  const testing::XmlDoc ok(html);
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(ok.strings("//h:h1").at(0), "Calibration report: session a<b & \"c\"");
  EXPECT_EQ(ok.number("count(//s:svg[@id='scatter-cam<1>'])"), 1);
  // Remove one closing tag: the check must fail.
  html.erase(html.find("</table>"), 8);
  EXPECT_FALSE(testing::XmlDoc(html).ok());
}

TEST(Report, MethodLSessionRendersAndShowsTheSolveResult) {
  testing::TempDir dir;
  LineSimConfig c;
  c.placements = 3;
  c.seed = 7;
  c.centre = SimCentreModel::AreaCentroid;
  c.render_options.supersample = 8;
  c.render_options.noise_sigma = 1.0;
  writeSimulatedLineSession(dir.path() / "s", c);
  const Session s = loadSession(dir.path() / "s");
  const LinePipelineResult res = solveLineSession(s);
  ReportOptions lo;
  lo.guidance.min_points = 6;  // a camera sees its range of the bar (LineMethod)
  const CalibrationReport r = buildReport(s, lineResultRecord(s, res, true), lo);
  ASSERT_TRUE(r.loo_run);
  const testing::XmlDoc d(renderHtml(r));
  ASSERT_TRUE(d.ok()) << d.error();
  expectPlotsAndImages(d, r);
  expectSolutionNumbers(d, r, res.report.adjusted, 3);
  EXPECT_NEAR(value(d, "loo_rms_px"), res.leave_one_out.predicted_rms_px, 5e-5);
  // The paper's rig: the cameras' point ranges do not overlap, so the distance check completes
  // each camera's bar image (eq. 1) and compares the distances of points 8-14 (7 points: 21
  // pairs per placement).
  const std::string headline = d.key("check.headline");
  EXPECT_NE(headline.find("completed by eq. (1)"), std::string::npos) << headline;
  EXPECT_NE(headline.find("over 63 pairs"), std::string::npos) << headline;
  const double rms_mm = std::stod(headline.substr(4));
  EXPECT_LT(rms_mm, 0.05);
  // With cam2 moved by 2 mm and turned by 60 arcsec the check must see it.
  LinePipelineResult bad = res;
  auto& T = bad.report.adjusted.cameras[1].T_base_cam;
  T.translation() += Eigen::Vector3d(2, 0, 0);
  T.linear() = T.linear() *
               Eigen::AngleAxisd(60 / kRadToArcsec, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const testing::XmlDoc db(renderHtml(buildReport(s, lineResultRecord(s, bad, true), lo)));
  ASSERT_TRUE(db.ok()) << db.error();
  const double bad_mm = std::stod(db.key("check.headline").substr(4));
  EXPECT_GT(bad_mm, 5 * rms_mm) << db.key("check.headline");
  EXPECT_EQ(r.targets.size(), 3u);  // one bar per placement in the rig views
  EXPECT_EQ(d.strings("//h:h2[@id='diff']").size(), 1u);
  EXPECT_FALSE(d.key("diff.none").empty());
}

// The session at `dir` stating tolerances of its intrinsics (and its target's scale), with every
// camera's intrinsics file off the truth the images were rendered with by about 1σ.
Session withIntrinsicsOff(const std::filesystem::path& dir, double target_scale_sigma) {
  Session s = loadSession(dir);
  s.tolerances.given = true;
  s.tolerances.intrinsics_sigma = {0.5, 0.5, 0.5, 0.5, 0, 0.002, 0, 0, 0, 0};
  (s.method == Method::R ? s.tolerances.plate_scale_sigma : s.tolerances.bar_scale_sigma) =
      target_scale_sigma;
  double sign = 1;
  for (auto& c : s.cameras) {
    c.intrinsics.fx += 0.5 * sign;
    c.intrinsics.fy -= 0.5 * sign;
    c.intrinsics.cx += 0.5;
    c.intrinsics.cy -= 0.5 * sign;
    sign = -sign;
  }
  saveSession(s);
  return loadSession(dir);
}

// Issue 19: with stated tolerances the adjustment refines the intrinsics and the target's scale,
// and its extrinsics belong to those. The report's residuals are the solver's: the residual RMS
// of each camera and overall equals the solve's fit, and the camera models shown are the refined.
void expectTheSolversResiduals(const Session& s) {
  const ResultRecord rec = calibrateSession(s).record;
  ReportOptions o;
  o.guidance.min_points = calibrationMethod(s.method).defaultMinPointsPerView();
  const CalibrationReport r = buildReport(s, rec, o);
  double ss = 0;
  int n = 0;
  for (const auto& c : rec.solution.cameras) {
    const CameraSection* sec = r.camera(c.camera);
    ASSERT_NE(sec, nullptr);
    EXPECT_EQ(static_cast<int>(sec->residuals.size()), c.points) << c.camera;
    EXPECT_NEAR(sec->rms_px, c.rms_px, 1e-9 * c.rms_px) << methodName(s.method) << " " << c.camera;
    ss += c.rms_px * c.rms_px * c.points;
    n += c.points;
    // Refined by more than the equality's tolerance could hide: the given intrinsics would give
    // other residuals.
    EXPECT_TRUE(c.intrinsics_refined) << c.camera;
    const CameraIntrinsics& given = s.camera(c.camera).intrinsics;
    EXPECT_GT(std::abs(c.intrinsics.fx - given.fx) + std::abs(c.intrinsics.cx - given.cx), 0.05)
        << c.camera;
    EXPECT_EQ(sec->intrinsics.fx, c.intrinsics.fx) << "the report shows another camera model";
    std::printf("%s %s: report rms %.10f px, solve rms %.10f px (fx given %.3f, refined %.3f)\n",
                methodName(s.method).c_str(), c.camera.c_str(), sec->rms_px, c.rms_px, given.fx,
                c.intrinsics.fx);
  }
  const double fit = std::sqrt(ss / n);
  EXPECT_NEAR(r.fit_rms_px, fit, 1e-9 * fit);
  std::printf("%s overall: report rms %.10f px, solve %.10f px\n", methodName(s.method).c_str(),
              r.fit_rms_px, fit);
  EXPECT_NE(rec.refined.target_scale, 1.0);
  std::printf("%s %s\n", methodName(s.method).c_str(), r.method_check.headline.c_str());
  if (s.method == Method::R) {
    // The reverse calculation with the given inputs, as before issue 19, for comparison: the
    // pipeline's own solve (the record keeps only the solver's).
    RodPipelineOptions po;
    po.leave_one_out = false;
    const RodPipelineResult direct = solveRodSession(s, po);
    const RodPipelineResult* rod = &direct;
    double rss = 0;
    int np = 0;
    for (const auto& p : reverseCalculation(rod->input, rod->joint)) {
      rss += p.rms_deviation_mm * p.rms_deviation_mm * p.points;
      np += p.points;
    }
    double ref_ss = 0;
    int ref_n = 0;
    for (const auto& p : rod->reverse) {
      ref_ss += p.rms_deviation_mm * p.rms_deviation_mm * p.points;
      ref_n += p.points;
    }
    ASSERT_GT(np, 0);
    ASSERT_EQ(ref_n, np);
    const double given_mm = std::sqrt(rss / np), refined_mm = std::sqrt(ref_ss / ref_n);
    std::printf("R reverse calculation: rms %.4f mm with the given inputs, %.4f mm as solved\n",
                given_mm, refined_mm);
    // The reverse calculation is the solver's: with the given intrinsics and plate it tests the
    // extrinsics against inputs they do not belong to (issue 19: 0.0002 mm became 0.0555 mm).
    EXPECT_LT(refined_mm, 0.2 * given_mm);
  }
}

TEST(Report, MethodRResidualsAreTheSolversWithRefinedIntrinsics) {
  testing::TempDir dir;
  RodSimOptions so;
  so.placements = 3;
  so.seed = 5;
  RenderOptions ro;
  ro.supersample = 8;
  ro.noise_sigma = 2.0;
  ro.blur_sigma_px = 0.8;
  writeSimulatedRodSession(dir.path() / "s", simulateRodRig(so), ro);
  expectTheSolversResiduals(withIntrinsicsOff(dir.path() / "s", 1e-4));
}

TEST(Report, MethodLResidualsAreTheSolversWithRefinedIntrinsics) {
  testing::TempDir dir;
  LineSimConfig c;
  c.placements = 3;
  c.seed = 7;
  c.centre = SimCentreModel::AreaCentroid;
  c.render_options.supersample = 8;
  c.render_options.noise_sigma = 2.0;
  writeSimulatedLineSession(dir.path() / "s", c);
  expectTheSolversResiduals(withIntrinsicsOff(dir.path() / "s", 1e-4));
}

}  // namespace
}  // namespace spancal::report
