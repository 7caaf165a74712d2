#pragma once
// The core of both methods' model-fit gates (calib/rod/rod_gate.hpp, calib/line/line_gate.hpp;
// issue 12 step 4, issue 20): does the model, with the inputs as given and their stated
// uncertainty, explain the images? What is the same for every method is written here once:
//   - the tally of image residuals and imaged circle sizes per camera and per view;
//   - the residual scale against the detector's own predicted centre 1σ (chi² over the dof,
//     each camera and view taking its share of the adjustment's dof);
//   - where a misfit sits (which cameras, which placements): one camera in every placement is
//     its own model (a focal length), two cameras in every placement two models exchanged, two
//     cameras in one placement two images exchanged, every view the scene (rod, target);
//   - the findings, the refined-input lines and the message;
//   - the diagnosis's candidates both methods re-solve with (a camera's intrinsics freed, two
//     cameras' intrinsics exchanged, two images of one placement exchanged, a placement left
//     out), their findings, and the naming of the culprit among those that let the images fit.
// A method adds what is its own: the prediction of a circle and its size, its inputs' priors,
// its own candidates (method R: rod offsets, the plate's scale) and the re-solve.
#include <array>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "calib/core/camera.hpp"

namespace spancal {

struct GateFinding {
  std::string what;    // "camera cam2", "rod group 1 offset", "target pitch"
  std::string detail;  // the figures
  std::string check;   // what the operator should check
};

struct ModelFitGate {
  bool pass = true;
  double sigma0_px = 0, predicted_sigma_px = 0;  // per axis; 0 where unknown
  double size_error = 0;  // imaged size / predicted − 1, area-weighted mean over every circle
  struct Camera {
    std::string camera;
    double sigma0_px = 0, chi2_ratio = 0;  // per axis; chi2_ratio = sigma0 / predicted
    double size_error = 0;                 // imaged size / predicted − 1 (mean over circles)
  };
  std::vector<Camera> cameras;
  std::vector<GateFinding> findings;  // empty when it passes
  std::string message() const;        // every finding, one per line
};

// Residuals and sizes per camera (index into the caller's camera list) and placement.
class ModelFitTally {
 public:
  explicit ModelFitTally(std::vector<std::string> cameras) : names_(std::move(cameras)) {}
  // One observed circle: squared image residual (px²), the detector's predicted 1σ per axis
  // and the blob's area (px², 0 where unknown), and the area the model predicts for it.
  void add(size_t camera, int placement, double e2, double sigma_px, double area_px,
           double predicted_area_px);
  // The same for a circle of a free view (issue 24): it counts for its camera and for the
  // adjustment's dof share, never as a placement.
  void addFree(size_t camera, int free_index, double e2, double sigma_px, double area_px,
               double predicted_area_px) {
    add(camera, -1 - free_index, e2, sigma_px, area_px, predicted_area_px);
  }
  // Residual scale over the detector's σ of one free view (0 without σ or dof, or unknown).
  double freeViewRatio(size_t camera, int free_index) const {
    return viewRatio(camera, -1 - free_index);
  }
  // Fills g.cameras, g.sigma0_px (the adjustment's, given) and g.predicted_sigma_px from the
  // adjustment's dof over every observed coordinate. Returns whether every circle had a σ.
  bool summarise(int dof, double sigma0_px, ModelFitGate& g);
  // Area-weighted mean linear size error over every circle (0 where no area is known).
  double sizeError() const;
  bool haveSizes() const;
  // Residual scale over the detector's σ of one view, of every view of a camera, of every view
  // of a placement (after summarise; 0 without σ or dof).
  double viewRatio(size_t camera, int placement) const;
  double cameraRatio(size_t camera) const;
  double placementRatio(int placement) const;
  std::vector<int> placements() const;  // placements only (no free views)
  const std::vector<std::string>& names() const { return names_; }

 private:
  struct Acc {
    double chi2 = 0, ssr = 0, size_sum = 0, size_w = 0;
    int n = 0, n_sigma = 0;
    void add(const Acc& o);
  };
  double ratio(const Acc& a) const;
  std::vector<std::string> names_;
  std::map<std::pair<size_t, int>, Acc> views_;
  double dof_frac_ = 0;
};

// Where the misfit sits, from the views' residual ratios against `limit`: in one placement (its
// ratio 3× every other placement's: an image that belongs elsewhere, a rod or camera that moved
// during it), or in every placement of some cameras (their own models), or spread over the
// scene. `cameras`: the cameras concerned, the worst first; `where`: a sentence with the
// figures (placements numbered from 1).
struct MisfitPattern {
  enum Kind { None, Placement, Cameras, Scene } kind = None;
  std::vector<size_t> cameras;
  int placement = -1;
  std::string where;
};
MisfitPattern misfitPattern(const ModelFitTally& tally, double limit);

// printf into a std::string (at most three numbers).
std::string gateFmt(const char* f, double a, double b = 0, double c = 0);

// "camera NAME: the images move its intrinsics far from the given ones (fx +7.1σ, …)" when any
// parameter moved by more than max_shift_sigma of its prior; worst: the largest |shift|.
bool intrinsicsShiftFinding(const std::string& camera, const std::array<double, 10>& shift_sigma,
                            double max_shift_sigma, GateFinding& out, double& worst);

// The residual-scale finding of every camera over `limit`, the worst first.
void addResidualScaleFindings(ModelFitGate& g, double limit, const std::string& check);

// The imaged-size finding when limit > 0 and |size error| > limit: "the imaged circles are
// +1.70 % the size " + what ("the given pitch (59.000 mm) and diameters predict at the solved
// poses").
void addSizeFinding(ModelFitGate& g, double size_error, double limit, const std::string& subject,
                    const std::string& what, const std::string& check);

// ---- The diagnosis: which single input, changed, lets the images fit (issue 24 item 4) ----

// A candidate change that let the images fit: the residual scale it brought back, how plausible
// the change is (its shift in units of its wide prior; 0 for a discrete change: an exchange),
// and its finding. A fallback (a placement left out) counts only when nothing else fits.
struct CandidateFit {
  double s0 = 0;
  double plausibility = 0;
  bool fallback = false;
  GateFinding finding;
  std::string how = "freed";  // "freed", "exchanged", "left out"
};

// "the images fit (residual scale 0.0034 px, from 0.1100 px)"
std::string imagesFitSentence(double s0_px, double s0_given_px);

// The wide prior a camera's intrinsics are freed with as a candidate (fx fy cx cy 30 px, k1
// 0.05, p1 p2 0.01; skew, k2, k3 held): wide enough for a focal length several % off.
IntrinsicsCovariance wideIntrinsicsPrior();

// The findings of the candidates both methods try. `fit`: imagesFitSentence(); `shift_sigma`:
// the freed camera's intrinsics shifts in units of the wide prior (the plausibility);
// `still`: what must have stayed still during a placement ("rod, plate and cameras").
CandidateFit cameraFreedFit(const std::string& camera, const std::string& fit,
                            const CameraIntrinsics& given, const CameraIntrinsics& freed,
                            const std::array<double, 10>& shift_sigma);
CandidateFit intrinsicsSwapFit(const std::string& a, const std::string& b, const std::string& fit);
CandidateFit imageSwapFit(const std::string& a, const std::string& b, int placement,
                          const std::string& fit);
CandidateFit placementLeftOutFit(int placement, const std::string& fit, const std::string& still);

// Pairs (i < j) of cameras of one image size: only those can have their intrinsics files or
// images exchanged (the detection refuses an image of another size already).
std::vector<std::pair<size_t, size_t>> sameSizePairs(const std::vector<CameraIntrinsics>& cameras);
// The same among the four cameras whose views fit worst in placement p (tally's indices).
std::vector<std::pair<size_t, size_t>> worstViewPairs(const ModelFitTally& tally, int placement,
                                                      const std::vector<CameraIntrinsics>& cameras);
// The placements, the worst-fitting first.
std::vector<int> placementsWorstFirst(const ModelFitTally& tally);

// "; the misfit sits " + where: the one sentence both methods end their diagnosis with.
std::string misfitSitsSentence(const MisfitPattern& where);

// The diagnosis's finding from the candidates that let the images fit: within 5 % of the best
// residual scale they fit equally (its own precision over a few thousand residuals is ~2 %) and
// every one is said, the most plausible first, with "both fit, the images cannot tell them
// apart"; `residual_only`: inputs that fit the residuals but not the imaged sizes; then where the
// misfit sits. With no candidate: "no single input, changed, lets the images fit" and where, or
// nullopt when nothing is over the limit.
std::optional<GateFinding> nameCulprit(std::vector<CandidateFit> fits,
                                       const std::vector<std::string>& residual_only,
                                       MisfitPattern where);

}  // namespace spancal
