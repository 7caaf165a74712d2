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
  // |imaged size / predicted − 1| (linear), mean over points, with each display's roll about
  // the bar fitted to the sizes (line_gate.cpp: the adjustment's roll, from the centroids'
  // perspective bias, is too weak for the sizes: at it, correct rendered sessions with displays
  // turned up to ±40° reached +5.9 %); 0: not checked.
  double max_size_error = 0.01;
  // Circles imaged smaller than this (diameter, px) are left out of the size check: at 10 px
  // the blobs' moments read +1.8…2.6 % large on rendered images (blur 0.8 px), at 13 px and
  // more within 0.1 % (the wide-pair and three-cameras rigs of calib/sim/line_mistakes.hpp).
  double min_size_px = 12;
  // On a misfit, re-solve with each candidate (above) and name the one that lets the images fit.
  bool diagnose = true;
  LineSolveOptions solver;  // how the candidates are re-solved (the pipeline's options)
};

using LineGateFinding = GateFinding;
using LineGate = ModelFitGate;

// given: the input as solved (observations with the detector's sigma_px and area_px, 0 where
// unknown: that part of the gate is skipped); rep: its joint solution (LineScheme::Joint).
LineGate checkLineModelFit(const LineSolveInput& given, const LineSolveReport& rep,
                           const LineGateOptions& options = {});

}  // namespace spancal
