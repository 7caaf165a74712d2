#pragma once
// The model-fit gate of a method-R solution (issue 12 step 4, issue 24 item 4), on the core both
// methods share (calib/optim/model_fit_gate.hpp): does the model, with the inputs as given and
// their stated uncertainty, explain the images? Refuses by name:
//   - residual scale: sigma0 against the detector's own predicted centre 1σ, overall and per
//     camera (chi² over the dof; a camera whose intrinsics belong to another camera, a wrong
//     rod offset or a wrong plate raise it);
//   - refined inputs against their priors: every intrinsic parameter, rod offset and the
//     plate scale that moved by more than max_shift_sigma of its prior σ;
//   - imaged circle sizes: the blob areas the detector measured against the areas the solved
//     poses predict for the stated pitch and diameters (a plate of 59 mm pitch typed for a
//     60 mm plate puts every view 1.7 % closer: rolls about the rod hide that in the poses,
//     the sizes do not).
// A misfit is traced to its input by re-solving with each candidate changed in turn: each rod
// offset freed (a wide prior), the plate scale freed, each camera's intrinsics freed, the
// intrinsics of two cameras of one image size exchanged, and — when the misfit sits in one
// placement — two of its images exchanged or the placement left out. A candidate explains the
// images when its residual scale comes back within max_chi2_ratio of the detector's σ AND the
// imaged sizes agree with it: a pitch typed wrong with the diameters right is fitted, in the
// residuals, by a rod offset as well as by the plate's scale, but only a pitch change leaves the
// sizes right (the freed plate scale with the diameters as given). Where two candidates fit
// equally (a rod offset and a plate of another size, pitch and diameters together, with two
// groups: each scales the whole scene) both are said, and what tells them apart.
// What the data cannot reveal is carried in the 1σ instead (docs/accuracy.md): a uniform scale
// error of the plate AND its circles, or of the rod, and anything with a single placement.
#include <string>
#include <vector>

#include "calib/optim/model_fit_gate.hpp"
#include "calib/rod/rod_solver.hpp"

namespace spancal {

struct RodGateOptions {
  // 3, not 2: at 1 grey level of noise the detector's predicted σ is half the scatter on
  // rendered images (0.0017 vs 0.0033 px, `spancal simulate rod`); the misfits it must catch
  // are 20-180× (docs/accuracy.md).
  double max_chi2_ratio = 3.0;    // sigma0 / predicted detector σ, overall and per camera
  double max_shift_sigma = 5.0;   // refined input vs its prior
  double max_size_error = 0.005;  // |imaged size / predicted − 1| (linear), mean over circles
  // On a misfit, re-solve with each candidate (above) and name the one that lets the images fit.
  bool diagnose = true;
};

using RodGateFinding = GateFinding;
using RodGate = ModelFitGate;

// input: the problem as solved (observations with the detector's centre_sigma_px and
// area_px, 0 where unknown: that part of the gate is then skipped); sol: its joint solution.
RodGate checkRodModelFit(const RodInput& input, const RodSolution& sol,
                         const RodGateOptions& options = {});

}  // namespace spancal
