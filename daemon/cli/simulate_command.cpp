#include <iostream>

#include "calib/sim/rod_session.hpp"
#include "daemon/cli/commands.hpp"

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
  return [args, rod]() {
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
    const Session s = writeSimulatedRodSession(args->out, rig, ro);
    std::cout << "wrote session " << s.id << " to " << args->out << ": " << s.cameras.size()
              << " cameras, " << s.placements.size() << " placements (ground truth in "
              << kGroundTruthFile << ")\n";
    return 0;
  };
}

}  // namespace spancal::cli
