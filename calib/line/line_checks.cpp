#include "calib/line/line_checks.hpp"

#include <cmath>
#include <set>

#include "calib/core/error.hpp"
#include "calib/core/parallel.hpp"
#include "calib/line/essential.hpp"

namespace spancal {

DistanceCheck checkPointDistances(const BarTarget& target, const std::vector<NamedCamera>& cameras,
                                  const std::map<std::string, Pose>& T_base_cam,
                                  const std::vector<TargetView>& views) {
  std::map<std::string, const CameraIntrinsics*> intr;
  for (const auto& c : cameras) intr[c.name] = &c.intrinsics;
  // placement -> id -> (T_cam_base, xn) of each camera that saw it
  std::map<int, std::map<int, std::pair<std::vector<Pose>, std::vector<Eigen::Vector2d>>>> obs;
  for (const auto& v : views) {
    if (!intr.count(v.camera) || !T_base_cam.count(v.camera))
      throw InputError("distance check: unknown camera " + v.camera);
    const Pose T_cam_base = T_base_cam.at(v.camera).inverse();
    for (const auto& p : v.circles) {
      auto& o = obs[v.placement][p.id];
      o.first.push_back(T_cam_base);
      o.second.push_back(intr[v.camera]->pixelToNormalised(p.centre_px));
    }
  }
  DistanceCheck out;
  double ss_all = 0;
  for (const auto& [pl, ids] : obs) {
    std::vector<std::pair<int, Eigen::Vector3d>> X;
    for (const auto& [id, o] : ids)
      if (o.first.size() >= 2) X.emplace_back(id, triangulate(o.first, o.second));
    if (X.size() < 2) continue;
    DistanceCheck::Placement r{pl, 0, 0, 0};
    for (size_t i = 0; i < X.size(); ++i)
      for (size_t j = i + 1; j < X.size(); ++j) {
        const double truth = std::abs(target.position(X[i].first) - target.position(X[j].first));
        const double e = (X[i].second - X[j].second).norm() - truth;
        r.rms_mm += e * e;
        r.max_abs_mm = std::max(r.max_abs_mm, std::abs(e));
        ++r.pairs;
      }
    ss_all += r.rms_mm;
    out.pairs += r.pairs;
    r.rms_mm = std::sqrt(r.rms_mm / r.pairs);
    out.placements.push_back(r);
  }
  if (out.pairs == 0)
    throw SolveError("distance check: no placement has two points seen by two or more cameras");
  out.rms_mm = std::sqrt(ss_all / out.pairs);
  return out;
}

LeaveOneOutCheck leaveOnePlacementOut(const LineSolveInput& input, const LineSolveOptions& options,
                                      const LineSolveReport& report, int max_placements,
                                      int threads) {
  const BarTarget target(input.target);
  const std::string base = report.adjusted.base_camera;
  const auto T_full = posesOf(report.adjusted);
  LeaveOneOutCheck out;
  double ss_fit = 0, n_fit = 0;
  for (const auto& v : report.adjusted.views)
    ss_fit += v.rms_px * v.rms_px * v.points, n_fit += v.points;
  out.fitted_rms_px = n_fit > 0 ? std::sqrt(ss_fit / n_fit) : 0;
  // Which placements can be left out is decided first, in order; the re-solves then run in
  // parallel (calib/core/parallel.hpp), each into its own slot, and are combined in placement
  // order: the result does not depend on the thread count.
  struct Job {
    const BarPlacement* left;
    std::vector<TargetView> rest, held;
    std::set<std::string> saw;
  };
  std::vector<Job> jobs;
  int done = 0;
  for (const auto& left : report.placements) {
    if (max_placements > 0 && done >= max_placements) break;
    ++done;
    Job job{&left, {}, {}, {}};
    for (const auto& v : input.views) {
      if (v.circles.empty()) continue;  // not seen
      (v.placement == left.placement ? job.held : job.rest).push_back(v);
    }
    for (const auto& v : job.held) job.saw.insert(v.camera);
    if (job.saw.size() < 2) {
      out.skipped.push_back({left.placement, "placement " + std::to_string(left.placement + 1) +
                                                 " is seen by " + std::to_string(job.saw.size()) +
                                                 " camera(s) of the input; a prediction needs 2"});
      continue;
    }
    // Without the placement, every non-base camera still needs 2 placements it shares with
    // another camera: with one, its rotation about that bar is not determined.
    std::map<std::string, std::set<int>> shared;
    {
      std::map<int, int> n_cams;
      for (const auto& v : job.rest) ++n_cams[v.placement];
      for (const auto& v : job.rest)
        if (n_cams[v.placement] >= 2) shared[v.camera].insert(v.placement);
    }
    std::string why;
    for (const auto& c : input.cameras)
      if (c.name != base && shared[c.name].size() < 2)
        why += std::string(why.empty() ? "" : "; ") + "camera " + c.name + " would keep " +
               std::to_string(shared[c.name].size()) +
               " placement(s) seen with another camera, method L needs 2";
    if (!why.empty()) {
      out.skipped.push_back(
          {left.placement, "without placement " + std::to_string(left.placement + 1) + ": " + why});
      continue;
    }
    jobs.push_back(std::move(job));
  }
  struct Slot {
    LeaveOneOutCheck::Placement r;
    double ssp = 0, np = 0;
  };
  std::vector<Slot> slots(jobs.size());
  parallelFor(jobs.size(), threads, [&](std::size_t i) {
    const Job& job = jobs[i];
    const BarPlacement& left = *job.left;
    std::vector<BarPlacement> init;
    for (const auto& p : report.placements)
      if (p.placement != left.placement) init.push_back(p);
    LineBundleOptions bo = options.bundle;
    bo.covariance = false;
    const LineBundleResult b = adjustLine(target, input.cameras, base, job.rest, T_full, init, bo);
    // Fit the held-out bar with the extrinsics of the others held fixed, through the cameras
    // that saw it (the base camera is listed for its frame even when it did not).
    std::vector<NamedCamera> held_cams;
    for (const auto& c : input.cameras)
      if (c.name == base || job.saw.count(c.name)) held_cams.push_back(c);
    LineBundleOptions fo = bo;
    fo.fix_cameras = true;
    const LineBundleResult f =
        adjustLine(target, held_cams, base, job.held, b.T_base_cam, {left}, fo);
    Slot& s = slots[i];
    s.r = {left.placement, 0, 0, 0, {job.saw.begin(), job.saw.end()}};
    for (const auto& v : f.views) s.ssp += v.rms_px * v.rms_px * v.points, s.np += v.points;
    s.r.predicted_rms_px = std::sqrt(s.ssp / s.np);
    for (const auto& [name, T] : b.T_base_cam) {
      const auto d = poseDifference(T_full.at(name), T);
      s.r.rotation_change_arcsec = std::max(s.r.rotation_change_arcsec, d.rotation_arcsec);
      s.r.translation_change_mm = std::max(s.r.translation_change_mm, d.translation_mm);
    }
  });
  double ss = 0, n = 0;
  for (const Slot& s : slots) {
    ss += s.ssp, n += s.np;
    out.placements.push_back(s.r);
  }
  out.predicted_rms_px = n > 0 ? std::sqrt(ss / n) : 0;
  return out;
}

}  // namespace spancal
