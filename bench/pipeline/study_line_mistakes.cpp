// The model-fit gate's diagnosis on rendered method-L sessions unlike the project's default
// (issue 24 item 4; docs/accuracy.md, "Input mistakes on method-L sessions unlike the
// default"), as study_rod_mistakes does for method R: for each seed and each rig of
// calib/sim/line_mistakes.hpp, the correct session and each input mistake, solved through the
// pipeline; per row whether it was refused, what the gate named first, whether that is right
// (lineGateNamedRight), the residual scale over the detector's σ, the imaged size error, the
// residual scale the named candidate brought back, and the seconds of the solve and of the gate
// (its diagnosis) alone. Then the count named right per mistake over the seeds.
//
//   study_line_mistakes [seeds=3] [first_seed=24]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "calib/pipeline/line_pipeline.hpp"
#include "calib/sim/line_mistakes.hpp"

#include "bench/support/gate_rows.hpp"

using namespace spancal;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 0, first = 0;
  if (!study::mistakeStudyArgs(argc, argv, seeds, first)) return 2;
  const auto root = std::filesystem::temp_directory_path() /
                    ("spancal-study-line-mistakes-" + std::to_string(::getpid()));
  study::NamedRightTally right;  // the slowest: the gate
  std::printf(
      "| seed | rig | mistake | refused | named first | right | σ0/σ_det | size error | "
      "candidate's σ0/σ_det | solve s | gate s |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int seed = first; seed < first + seeds; ++seed) {
    for (const LineMistakeRig& rig : unlikeLineRigs(static_cast<std::uint64_t>(seed))) {
      const auto dir = root / (rig.name + "-" + std::to_string(seed));
      std::vector<LineMistake> all = {LineMistake::None};
      all.insert(all.end(), std::begin(kLineMistakes), std::end(kLineMistakes));
      for (LineMistake m : all) {
        double solve_s = 0, gate_s = 0;
        const std::string label =
            "seed " + std::to_string(seed) + " " + rig.name + " " + lineMistakeName(m);
        const study::GateRow row = study::runGateRow(
            [&] {
              const Session s =
                  writeLineMistakeSession(dir, std::to_string(static_cast<int>(m)), rig, m);
              LinePipelineOptions po;
              po.leave_one_out = false;
              auto t0 = std::chrono::steady_clock::now();
              const LinePipelineResult r = solveLineSession(s, po);
              solve_s = since(t0);
              for (const auto& d : r.detections)
                if (!d.detection.found)
                  std::fprintf(stderr, "%s: placement %d %s not used: %s\n", label.c_str(),
                               d.placement + 1, d.camera.c_str(), d.detection.reason.c_str());
              // The gate again, timed on its own (the pipeline's includes it).
              LineGateOptions o;
              o.solver.base_camera = s.base_camera;
              t0 = std::chrono::steady_clock::now();
              const LineGate g = checkLineModelFit(r.input, r.report, o);
              gate_s = since(t0);
              solve_s -= gate_s;
              return g;
            },
            [&](const ModelFitGate& g, std::string* why) {
              return lineGateNamedRight(rig, m, g, why);
            },
            label);
        const bool ok = row.right;
        const std::string key = rig.name + " / " + lineMistakeName(m);
        right.add(key, ok, gate_s);
        std::printf("| %d | %s | %s | %s | %s | %s | %.1f | %+.2f %% | %s | %.1f | %.1f |\n", seed,
                    rig.name.c_str(), lineMistakeName(m), row.refused ? "yes" : "no",
                    row.named.c_str(), ok ? "yes" : "**no**", row.ratio, 100 * row.size,
                    row.fixedText().c_str(), solve_s, gate_s);
        std::fflush(stdout);
      }
      std::filesystem::remove_all(dir);
    }
  }
  right.print();
  std::filesystem::remove_all(root);
  return 0;
}
