#include <iostream>

#include "calib/sim/line_session.hpp"
#include "calib/sim/rod_session.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/cli/progress.hpp"

namespace spancal::cli {

namespace {
struct SimulateArgs {
  std::string out;
  uint64_t seed = 1;
  int cameras = 2;
  int placements = 3;
  double noise = 1.0;
  double blur = 0.7;
  int bit_depth = 8;
};
}  // namespace

Runner addSimulateCommand(CLI::App& app) {
  auto* sim = app.add_subcommand("simulate", "Write a rendered session with its ground truth");
  sim->require_subcommand(1);
  auto args = std::make_shared<SimulateArgs>();
  auto* rod = sim->add_subcommand("rod", "Method R: circle-grid target translated along a rod");
  rod->add_option("--out", args->out, "Session directory to create")->required();
  rod->add_option("--seed", args->seed, "Seed of the rig, placements and image noise");
  rod->add_option("--cameras", args->cameras, "Number of cameras (one per rod pin group)")
      ->check(CLI::Range(2, 16));
  rod->add_option("--placements", args->placements, "Rod placements (attitudes)")
      ->check(CLI::Range(1, 200));
  rod->add_option("--noise", args->noise, "Image noise sigma, grey levels")
      ->check(CLI::Range(0.0, 50.0));
  rod->add_option("--blur", args->blur, "Gaussian blur sigma, px")->check(CLI::Range(0.0, 5.0));
  rod->add_option("--bit-depth", args->bit_depth, "8 or 16")->check(CLI::IsMember({8, 16}));
  auto largs = std::make_shared<SimulateArgs>();
  largs->placements = 40;
  largs->noise = 1.0;
  auto* line = sim->add_subcommand(
      "line", "Method L: one-dimensional bar target (the paper's LCD bar, 1392x1040 cameras)");
  line->add_option("--out", largs->out, "Session directory to create")->required();
  line->add_option("--seed", largs->seed, "Seed of the placements and image noise");
  line->add_option("--cameras", largs->cameras, "2 (the paper's rig) or 3")
      ->check(CLI::Range(2, 3));
  line->add_option("--placements", largs->placements, "Bar placements")->check(CLI::Range(2, 200));
  line->add_option("--noise", largs->noise, "Image noise sigma, grey levels")
      ->check(CLI::Range(0.0, 50.0));
  line->add_option("--blur", largs->blur, "Gaussian blur sigma, px")->check(CLI::Range(0.0, 5.0));
  return [args, rod, largs, line]() {
    if (line->parsed()) {
      LineSimConfig c;
      c.cameras = paperRig(largs->cameras == 3);
      // The third camera mirrors camera 2 and sees the same points (paperRig); without its
      // range the detector could not tell the bar's two ends apart in its images.
      if (largs->cameras == 3) c.target.camera_ranges["cam3"] = c.target.camera_ranges.at("cam2");
      c.placements = largs->placements;
      c.seed = largs->seed;
      c.centre = SimCentreModel::AreaCentroid;
      c.render_options.noise_sigma = largs->noise;
      c.render_options.blur_sigma_px = largs->blur;
      c.render_options.supersample = 16;
      c.render_options.seed = largs->seed;
      const Session s = [&] {
        Progress p("simulate line: rendering " + std::to_string(c.placements) + " placements x " +
                   std::to_string(c.cameras.size()) + " cameras");
        return writeSimulatedLineSession(largs->out, c);
      }();
      std::cout << "wrote session " << s.id << " to " << largs->out << ": " << s.cameras.size()
                << " cameras, " << s.placements.size() << " placements (ground truth in "
                << kGroundTruthFile << ")\n";
      return 0;
    }
    if (!rod->parsed()) return 2;
    RodSimOptions o;
    o.cameras = args->cameras;
    o.placements = args->placements;
    o.seed = args->seed;
    const RodSimulation rig = simulateRodRig(o);
    RenderOptions ro;
    ro.seed = args->seed;
    ro.noise_sigma = args->noise * (args->bit_depth == 16 ? 257.0 : 1.0);
    ro.blur_sigma_px = args->blur;
    ro.bit_depth = args->bit_depth;
    ro.supersample = 16;
    const Session s = [&] {
      Progress p("simulate rod: rendering " + std::to_string(o.placements) + " placements x " +
                 std::to_string(o.cameras) + " cameras");
      return writeSimulatedRodSession(args->out, rig, ro);
    }();
    std::cout << "wrote session " << s.id << " to " << args->out << ": " << s.cameras.size()
              << " cameras, " << s.placements.size() << " placements (ground truth in "
              << kGroundTruthFile << ")\n";
    return 0;
  };
}

}  // namespace spancal::cli
