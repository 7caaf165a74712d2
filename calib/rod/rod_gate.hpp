#pragma once
// The model-fit gate of a method-R solution (issue 12 step 4): does the model, with the inputs
// as given and their stated uncertainty, explain the images? Refuses by name:
//   - residual scale: sigma0 against the detector's own predicted centre 1σ, overall and per
//     camera (chi² over the dof; a camera whose intrinsics belong to another camera, a wrong
//     rod offset or a wrong plate raise it);
//   - refined inputs against their priors: every intrinsic parameter, rod offset and the
//     plate scale that moved by more than max_shift_sigma of its prior σ;
//   - imaged circle sizes: the blob areas the detector measured against the areas the solved
//     poses predict for the stated pitch and diameters (a plate of 59 mm pitch typed for a
//     60 mm plate puts every view 1.7 % closer: rolls about the rod hide that in the poses,
//     the sizes do not).
// A misfit the residual scale shows is traced to its input by re-solving with each candidate
// freed in turn (a wide prior): the one that brings the residual scale back is named first.
// What the data cannot reveal is carried in the 1σ instead (docs/accuracy.md): a uniform scale
// error of the plate AND its circles, or of the rod, and anything with a single placement.
#include <string>
#include <vector>

#include "calib/rod/rod_solver.hpp"

namespace spancal {

struct RodGateOptions {
  // 3, not 2: at 1 grey level of noise the detector's predicted σ is half the scatter on
  // rendered images (0.0017 vs 0.0033 px, `spancal simulate rod`); the misfits it must catch
  // are 20-180× (docs/accuracy.md).
  double max_chi2_ratio = 3.0;    // sigma0 / predicted detector σ, overall and per camera
  double max_shift_sigma = 5.0;   // refined input vs its prior
  double max_size_error = 0.005;  // |imaged size / predicted − 1| (linear), mean over circles
  // On a misfit, re-solve with each rod offset, the plate scale and each camera's intrinsics
  // freed in turn, and name the one that lets the images fit.
  bool diagnose = true;
};

struct RodGateFinding {
  std::string what;    // "camera cam2", "rod group B offset", "plate pitch and diameters"
  std::string detail;  // the figures
  std::string check;   // what the operator should check
};

struct RodGate {
  bool pass = true;
  double sigma0_px = 0, predicted_sigma_px = 0;  // per axis
  struct Camera {
    std::string camera;
    double sigma0_px = 0, chi2_ratio = 0;  // per axis; chi2_ratio = (sigma0 / predicted)
    double size_error = 0;                 // imaged size / predicted − 1 (mean over circles)
  };
  std::vector<Camera> cameras;
  std::vector<RodGateFinding> findings;  // empty when it passes
  std::string message() const;           // every finding, one per line
};

// input: the problem as solved (observations with the detector's centre_sigma_px and
// area_px, 0 where unknown: that part of the gate is then skipped); sol: its joint solution.
RodGate checkRodModelFit(const RodInput& input, const RodSolution& sol,
                         const RodGateOptions& options = {});

}  // namespace spancal
