#include "calib/sim/rig_simulation.hpp"

#include "calib/core/error.hpp"
#include "calib/io/session.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/sim/line_session.hpp"
#include "calib/sim/rod_session.hpp"

namespace spancal {

namespace {

namespace fs = std::filesystem;

// Placements [first, first + count) of a simulated rig, renumbered from 0.
RodSimulation placementsOf(const RodSimulation& sim, int first, int count) {
  RodSimulation out = sim;
  out.input.views.clear();
  out.truth.T_base_rod.clear();
  for (TargetView v : sim.input.views)
    if (v.placement >= first && v.placement < first + count) {
      v.placement -= first;
      out.input.views.push_back(v);
    }
  for (const auto& [p, T] : sim.truth.T_base_rod)
    if (p >= first && p < first + count) out.truth.T_base_rod[p - first] = T;
  return out;
}

RenderedViews loadViews(const Session& s) {
  RenderedViews m;
  for (std::size_t k = 0; k < s.placements.size(); ++k)
    for (const auto& v : s.placements[k].views)
      m[{static_cast<int>(k), s.cameraIndex(v.camera)}] = {loadViewImage(s, v), v.group};
  return m;
}

// Method R: the circle grid on the rod; check placements are further placements of the same
// simulated rig, each rendered as a session of its own.
class RodRigSimulation final : public RigSimulation {
 public:
  RodRigSimulation(const fs::path& dir, const RigSimOptions& o) {
    RodSimOptions so;
    so.cameras = o.cameras;
    so.placements = o.placements + o.check_placements;
    so.seed = o.seed;
    so.spacing_mm = o.rod_spacing_mm;
    RenderOptions ro;
    ro.seed = o.seed;
    ro.blur_sigma_px = o.blur_sigma_px;
    ro.noise_sigma = o.noise_sigma;
    const RodSimulation sim = simulateRodRig(so);
    writeSimulatedRodSession(dir, placementsOf(sim, 0, o.placements), ro);
    if (o.check_placements > 0) {
      check_ = placementsOf(sim, o.placements, o.check_placements);
      render_ = ro;
      render_.seed = o.seed * 7919 + 104729;  // image noise of its own
    }
  }
  std::vector<Pose> checkTruth() const override {
    return check_.input.views.empty() ? std::vector<Pose>{} : check_.truth.T_base_cam;
  }
  void setCheckTruth(int camera, const Pose& T) override {
    check_.truth.T_base_cam.at(static_cast<std::size_t>(camera)) = T;
  }
  RenderedViews renderCheck(const fs::path& scratch, int render) const override {
    const fs::path out = scratch / ("rendered_check_" + std::to_string(render));
    writeSimulatedRodSession(out, check_, render_);
    return loadViews(loadSession(out));
  }

 private:
  RodSimulation check_;  // the check placements (renumbered from 0) and the rig's truth
  RenderOptions render_;
};

// Method L: the bar in front of pairs of the paper's rig (a third camera mirrors the second);
// check placements are drawn apart and rendered in memory from the (moved) truth.
class LineRigSimulation final : public RigSimulation {
 public:
  LineRigSimulation(const fs::path& dir, const RigSimOptions& o) {
    if (o.cameras != 2 && o.cameras != 3)
      throw InputError("demo rig: method L simulates 2 or 3 cameras, not " +
                       std::to_string(o.cameras));
    LineSimConfig c;
    c.cameras = paperRig(o.cameras == 3);
    if (o.cameras == 3) c.target.camera_ranges["cam3"] = {11, 20};  // as cam2, mirrored
    c.placements = o.placements;
    c.seed = o.seed;
    c.centre = SimCentreModel::AreaCentroid;
    c.render_options.noise_sigma = o.noise_sigma;
    c.render_options.blur_sigma_px = o.blur_sigma_px;
    c.render_options.seed = o.seed;
    writeSimulatedLineSession(dir, c);
    if (o.check_placements > 0) {
      // The same rig (paperRig is fixed), placements of their own: check placement k is for
      // pair 1 + k % (cameras − 1), as the plan's (and so the check plan's) placements are.
      config_ = c;
      config_.placements = o.check_placements * (o.cameras - 1);
      config_.evaluation_placements = 0;
      config_.seed = o.seed * 7919 + 104729;
      config_.render = false;  // renderCheck() renders from the (moved) truth
      config_.render_options.seed = config_.seed;
      check_ = simulateLineSession(config_);
    }
  }
  std::vector<Pose> checkTruth() const override {
    std::vector<Pose> T;
    if (check_.placements.empty()) return T;
    for (const auto& c : check_.truth) T.push_back(c.T_base_cam);
    return T;
  }
  void setCheckTruth(int camera, const Pose& T) override {
    check_.truth.at(static_cast<std::size_t>(camera)).T_base_cam = T;
  }
  RenderedViews renderCheck(const fs::path& /*scratch*/, int render) const override {
    RenderedViews views;
    const BarTarget target(config_.target);
    for (const auto& pl : check_.placements)
      for (const auto& name : pl.cameras)
        for (std::size_t i = 0; i < check_.truth.size(); ++i)
          if (check_.truth[i].name == name) {
            RenderOptions ro = config_.render_options;
            ro.seed = config_.seed * 7919 + static_cast<std::uint64_t>(pl.truth.placement) * 31 +
                      i + static_cast<std::uint64_t>(render) * 1000003;
            views[{pl.truth.placement, static_cast<int>(i)}] = {
                renderBarImage(target, check_.truth[i], pl, ro, config_.clutter_discs,
                               config_.seed + static_cast<std::uint64_t>(pl.truth.placement)),
                ""};
          }
    return views;
  }

 private:
  LineSimSession check_;  // the check placements and the rig's truth
  LineSimConfig config_;
};

}  // namespace

std::unique_ptr<RigSimulation> simulateRodRigSession(const fs::path& dir, const RigSimOptions& o) {
  return std::make_unique<RodRigSimulation>(dir, o);
}

std::unique_ptr<RigSimulation> simulateLineRigSession(const fs::path& dir, const RigSimOptions& o) {
  return std::make_unique<LineRigSimulation>(dir, o);
}

}  // namespace spancal
