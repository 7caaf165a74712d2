// The model-fit gate's diagnosis on rendered method-R sessions unlike the project's default
// (issue 24 item 4; docs/accuracy.md, "Input mistakes on sessions unlike the default"): for
// each seed and each rig of calib/sim/rod_mistakes.hpp, the correct session and each input
// mistake, solved through the pipeline; per row whether it was refused, what the gate named
// first, whether that is right (rodGateNamedRight), the residual scale over the detector's σ,
// the imaged size error, and the residual scale the named candidate brought back. Then the
// count named right per mistake over the seeds.
//
//   study_rod_mistakes [seeds=3] [first_seed=24]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/sim/rod_mistakes.hpp"

#include "bench/support/command_line.hpp"

using namespace spancal;

int main(int argc, char** argv) {
  int seeds = 3, first = 24;
  if (!study::CommandLine()
           .positional("seeds", seeds)
           .positional("first_seed", first)
           .parse(argc, argv))
    return 2;
  const auto root = std::filesystem::temp_directory_path() /
                    ("spancal-study-rod-mistakes-" + std::to_string(::getpid()));
  std::map<std::string, std::pair<int, int>> right;  // "rig / mistake" -> (right, runs)
  std::printf(
      "| seed | rig | mistake | refused | named first | right | σ0/σ_det | size error | "
      "candidate's σ0/σ_det | s |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (int seed = first; seed < first + seeds; ++seed) {
    for (const RodMistakeRig& rig : unlikeRodRigs(static_cast<std::uint64_t>(seed))) {
      RenderOptions ro;
      ro.seed = static_cast<std::uint64_t>(seed);
      ro.blur_sigma_px = 0.8;
      ro.noise_sigma = 2.0;
      ro.supersample = 8;
      const auto dir = root / (rig.name + "-" + std::to_string(seed));
      std::vector<RodMistake> all = {RodMistake::None};
      all.insert(all.end(), std::begin(kRodMistakes), std::end(kRodMistakes));
      for (RodMistake m : all) {
        const auto t0 = std::chrono::steady_clock::now();
        std::string named = "—", why;
        bool refused = false, ok = false;
        double ratio = 0, size = 0, fixed = 0;
        try {
          const Session s =
              writeRodMistakeSession(dir, std::to_string(static_cast<int>(m)), rig, m, ro);
          RodPipelineOptions po;
          po.leave_one_out = false;
          const RodGate g = solveRodSession(s, po).gate;
          refused = !g.pass;
          ok = rodGateNamedRight(rig, m, g, &why);
          ratio = g.predicted_sigma_px > 0 ? g.sigma0_px / g.predicted_sigma_px : 0;
          size = g.size_error;
          if (!g.findings.empty()) {
            named = g.findings.front().what;
            const std::string& d = g.findings.front().detail;
            const size_t at = d.find("residual scale ");
            if (at != std::string::npos && g.predicted_sigma_px > 0)
              fixed = std::atof(d.c_str() + at + 15) / g.predicted_sigma_px;
          }
          if (!ok)
            std::fprintf(stderr, "seed %d %s %s: %s\n%s\n", seed, rig.name.c_str(),
                         rodMistakeName(m), why.c_str(), g.message().c_str());
        } catch (const std::exception& e) {
          refused = true;
          named = std::string("solve refused: ") + e.what();
        }
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        auto& r = right[rig.name + " / " + rodMistakeName(m)];
        r.first += ok, ++r.second;
        std::printf("| %d | %s | %s | %s | %s | %s | %.1f | %+.2f %% | %s | %.1f |\n", seed,
                    rig.name.c_str(), rodMistakeName(m), refused ? "yes" : "no", named.c_str(),
                    ok ? "yes" : "**no**", ratio, 100 * size,
                    fixed > 0 ? std::to_string(fixed).substr(0, 4).c_str() : "—", secs);
        std::fflush(stdout);
      }
      std::filesystem::remove_all(dir);
    }
  }
  std::printf("\n| rig / mistake | named right (passed, for correct) |\n|---|---|\n");
  for (const auto& [k, r] : right) std::printf("| %s | %d/%d |\n", k.c_str(), r.first, r.second);
  std::filesystem::remove_all(root);
  return 0;
}
