#include "bench/support/gate_rows.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "bench/support/command_line.hpp"

namespace spancal::study {

std::string GateRow::fixedText() const {
  return fixed > 0 ? std::to_string(fixed).substr(0, 4) : "—";
}

GateRow gateRow(const ModelFitGate& g) {
  GateRow r;
  r.refused = !g.pass;
  r.ratio = g.predicted_sigma_px > 0 ? g.sigma0_px / g.predicted_sigma_px : 0;
  r.size = g.size_error;
  if (!g.findings.empty()) {
    r.named = g.findings.front().what;
    // The named candidate's finding says the residual scale it brought back.
    const std::string& d = g.findings.front().detail;
    const size_t at = d.find("residual scale ");
    if (at != std::string::npos && g.predicted_sigma_px > 0)
      r.fixed = std::atof(d.c_str() + at + 15) / g.predicted_sigma_px;
  }
  return r;
}

GateRow runGateRow(const std::function<ModelFitGate()>& solve,
                   const std::function<bool(const ModelFitGate&, std::string*)>& named_right,
                   const std::string& label) {
  GateRow row;
  try {
    const ModelFitGate g = solve();
    row = gateRow(g);
    std::string why;
    row.right = named_right(g, &why);
    if (!row.right)
      std::fprintf(stderr, "%s: %s\n%s\n", label.c_str(), why.c_str(), g.message().c_str());
  } catch (const std::exception& e) {
    row.refused = true;
    row.named = std::string("solve refused: ") + e.what();
  }
  return row;
}

bool mistakeStudyArgs(int argc, char** argv, int& seeds, int& first) {
  seeds = 3, first = 24;
  return CommandLine().positional("seeds", seeds).positional("first_seed", first).parse(argc, argv);
}

void NamedRightTally::add(const std::string& key, bool right, double seconds) {
  auto& [n_right, runs, slowest] = rows_[key];
  n_right += right, ++runs, slowest = std::max(slowest, seconds);
}

void NamedRightTally::print() const {
  std::printf(
      "\n| rig / mistake | named right (passed, for correct) | slowest s |\n|---|---|---|\n");
  for (const auto& [k, r] : rows_)
    std::printf("| %s | %d/%d | %.1f |\n", k.c_str(), std::get<0>(r), std::get<1>(r),
                std::get<2>(r));
}

}  // namespace spancal::study
