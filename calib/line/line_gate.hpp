#pragma once
// The model-fit gate of a method-L solution (issue 12 step 4), on the core both methods share
// (calib/optim/model_fit_gate.hpp), as method R's (calib/rod/rod_gate.hpp): does the model, with
// the inputs as given and their stated uncertainty, explain the images? Refuses by name:
//   - residual scale: sigma0 per camera against the detector's own predicted centre 1σ
//     (intrinsics of another camera, a refocused lens);
//   - refined inputs against their priors: every intrinsic parameter and the bar spacing that
//     moved by more than max_shift_sigma of its prior σ (the intrinsics files of two cameras
//     swapped: the paper's cameras differ by 52 px in f and 14 px in cx);
//   - imaged circle sizes (opt-in, LineGateOptions::max_size_error): the blob areas against
//     the areas the solved bar placements predict for the stated spacing and diameters. A
//     spacing typed wrong (16.84 for 15.84 mm) puts every placement 6 % too far: the residuals
//     cannot show it (the bar's spacing is a uniform scale of the scene, and the cameras use
//     disjoint points), the sizes can, when the display rolls are well determined.
// What the data cannot reveal, carried in the 1σ instead (docs/accuracy.md): a wrong display
// pitch (spacing and circle diameters together, e.g. a display of another pixel pitch), which
// scales the scene uniformly.
#include <string>
#include <vector>

#include "calib/line/line_solver.hpp"
#include "calib/optim/model_fit_gate.hpp"

namespace spancal {

struct LineGateOptions {
  double max_chi2_ratio = 3.0;   // sigma0 / predicted detector σ per camera (rod_gate.hpp)
  double max_shift_sigma = 5.0;  // refined input vs its prior
  // |imaged size / predicted − 1| (linear), mean over points; 0: not checked (default). Off by
  // default: the blob area depends on the display's roll about the bar, which the images
  // determine only weakly (through the perspective bias), so on correct rendered sessions
  // with displays turned up to ±40° the mean size error reached +4.8 % (study_line_tolerances,
  // docs/accuracy.md) — as large as a wrong spacing. With the roll known well (displays facing
  // the cameras) 0.02 separates a correct session (−0.7 %) from 16.84 mm typed for 15.84
  // (+6.3 %; tests/calib/line/test_line_tolerances.cpp). A roll-free check would use the
  // blobs' extent along the bar (not yet done).
  double max_size_error = 0;
};

using LineGateFinding = GateFinding;
using LineGate = ModelFitGate;

// given: the input as solved (observations with the detector's sigma_px and area_px, 0 where
// unknown: that part of the gate is skipped); rep: its joint solution (LineScheme::Joint).
LineGate checkLineModelFit(const LineSolveInput& given, const LineSolveReport& rep,
                           const LineGateOptions& options = {});

}  // namespace spancal
