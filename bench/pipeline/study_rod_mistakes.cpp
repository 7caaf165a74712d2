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
#include <map>
#include <string>

#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/sim/rod_mistakes.hpp"

#include "bench/support/gate_rows.hpp"

using namespace spancal;

int main(int argc, char** argv) {
  int seeds = 0, first = 0;
  if (!study::mistakeStudyArgs(argc, argv, seeds, first)) return 2;
  const auto root = std::filesystem::temp_directory_path() /
                    ("spancal-study-rod-mistakes-" + std::to_string(::getpid()));
  study::NamedRightTally right;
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
        const study::GateRow row = study::runGateRow(
            [&] {
              const Session s =
                  writeRodMistakeSession(dir, std::to_string(static_cast<int>(m)), rig, m, ro);
              RodPipelineOptions po;
              po.leave_one_out = false;
              return solveRodSession(s, po).gate;
            },
            [&](const ModelFitGate& g, std::string* why) {
              return rodGateNamedRight(rig, m, g, why);
            },
            "seed " + std::to_string(seed) + " " + rig.name + " " + rodMistakeName(m));
        const bool ok = row.right;
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        right.add(rig.name + " / " + rodMistakeName(m), ok, secs);
        std::printf("| %d | %s | %s | %s | %s | %s | %.1f | %+.2f %% | %s | %.1f |\n", seed,
                    rig.name.c_str(), rodMistakeName(m), row.refused ? "yes" : "no",
                    row.named.c_str(), ok ? "yes" : "**no**", row.ratio, 100 * row.size,
                    row.fixedText().c_str(), secs);
        std::fflush(stdout);
      }
      std::filesystem::remove_all(dir);
    }
  }
  right.print();
  std::filesystem::remove_all(root);
  return 0;
}
