#pragma once
// One row of the input-mistake studies (bench/pipeline/study_rod_mistakes,
// study_line_mistakes), read off the model-fit gate (calib/optim/model_fit_gate.hpp).
#include <functional>
#include <map>
#include <string>
#include <tuple>

#include "calib/optim/model_fit_gate.hpp"

namespace spancal::study {

struct GateRow {
  bool refused = false;
  std::string named = "—";  // the first finding's subject
  double ratio = 0;         // σ0 over the detector's predicted σ
  double size = 0;          // imaged size error (linear)
  double fixed = 0;    // σ0 over the detector's σ once the named candidate is applied; 0: none
  bool right = false;  // named right (passed, for a correct session)
  std::string fixedText() const;  // "1.12" or "—"
};

GateRow gateRow(const ModelFitGate& g);

// Runs `solve` (one session through its pipeline to the gate) and reads its row, with
// `named_right` into row.right; a solve that throws is a refused row ("solve refused: …"). What
// was named wrong goes to stderr after `label`.
GateRow runGateRow(const std::function<ModelFitGate()>& solve,
                   const std::function<bool(const ModelFitGate&, std::string*)>& named_right,
                   const std::string& label);

// The studies' command line, `[seeds=3] [first_seed=24]`; false (with the usage said) on a bad one.
bool mistakeStudyArgs(int argc, char** argv, int& seeds, int& first_seed);

// Named right per "rig / mistake" over the seeds, and the slowest gate (or session) in seconds.
class NamedRightTally {
 public:
  void add(const std::string& key, bool right, double seconds);
  void print() const;  // the table

 private:
  std::map<std::string, std::tuple<int, int, double>> rows_;  // right, runs, slowest
};

}  // namespace spancal::study
