#include "calib/optim/model_fit_gate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "calib/core/intrinsic_names.hpp"

namespace spancal {

std::string gateFmt(const char* f, double a, double b, double c) {
  char buf[240];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

std::string ModelFitGate::message() const {
  std::string m;
  for (const auto& f : findings)
    m += (m.empty() ? "" : "\n") + f.what + ": " + f.detail + "; check " + f.check;
  return m;
}

void ModelFitTally::Acc::add(const Acc& o) {
  chi2 += o.chi2, ssr += o.ssr, size_sum += o.size_sum, size_w += o.size_w;
  n += o.n, n_sigma += o.n_sigma;
}

void ModelFitTally::add(size_t camera, int placement, double e2, double sigma_px, double area_px,
                        double predicted_area_px) {
  Acc& a = views_[{camera, placement}];
  a.ssr += e2;
  ++a.n;
  if (sigma_px > 0) {
    a.chi2 += e2 / (sigma_px * sigma_px);
    ++a.n_sigma;
  }
  // Linear size ratio, weighted by the circle's area (the large circles' rims are measured
  // more precisely).
  if (area_px > 0 && predicted_area_px > 0) {
    a.size_sum += area_px * (std::sqrt(area_px / predicted_area_px) - 1);
    a.size_w += area_px;
  }
}

double ModelFitTally::ratio(const Acc& a) const {
  const double dof = 2.0 * a.n * dof_frac_;
  return a.n_sigma == a.n && a.n > 0 && dof > 0 ? std::sqrt(a.chi2 / dof) : 0;
}

bool ModelFitTally::summarise(int dof, double sigma0_px, ModelFitGate& g) {
  Acc all;
  for (const auto& [key, a] : views_) all.add(a);
  // Each camera and view takes its share of the adjustment's dof.
  dof_frac_ = all.n > 0 ? static_cast<double>(dof) / (2.0 * all.n) : 0;
  g.sigma0_px = sigma0_px;
  g.size_error = sizeError();
  const bool have_sigma = all.n_sigma == all.n && all.n > 0 && dof_frac_ > 0;
  if (have_sigma && sigma0_px > 0)
    g.predicted_sigma_px = sigma0_px / std::sqrt(all.chi2 / (2.0 * all.n * dof_frac_));
  g.cameras.clear();
  for (size_t c = 0; c < names_.size(); ++c) {
    Acc a;
    for (const auto& [key, v] : views_)
      if (key.first == c) a.add(v);
    ModelFitGate::Camera rc;
    rc.camera = names_[c];
    const double dof_c = 2.0 * a.n * dof_frac_;
    rc.sigma0_px = dof_c > 0 ? std::sqrt(a.ssr / dof_c) : 0;
    rc.chi2_ratio = ratio(a);
    rc.size_error = a.size_w > 0 ? a.size_sum / a.size_w : 0;
    g.cameras.push_back(rc);
  }
  return have_sigma;
}

double ModelFitTally::sizeError() const {
  double s = 0, w = 0;
  for (const auto& [key, a] : views_) s += a.size_sum, w += a.size_w;
  return w > 0 ? s / w : 0;
}

bool ModelFitTally::haveSizes() const {
  for (const auto& [key, a] : views_)
    if (a.size_w > 0) return true;
  return false;
}

double ModelFitTally::viewRatio(size_t camera, int placement) const {
  const auto it = views_.find({camera, placement});
  return it == views_.end() ? 0 : ratio(it->second);
}

double ModelFitTally::cameraRatio(size_t camera) const {
  Acc a;
  for (const auto& [key, v] : views_)
    if (key.first == camera) a.add(v);
  return ratio(a);
}

double ModelFitTally::placementRatio(int placement) const {
  Acc a;
  for (const auto& [key, v] : views_)
    if (key.second == placement) a.add(v);
  return ratio(a);
}

std::vector<int> ModelFitTally::placements() const {
  std::set<int> p;
  for (const auto& [key, a] : views_)
    if (key.second >= 0) p.insert(key.second);
  return {p.begin(), p.end()};
}

MisfitPattern misfitPattern(const ModelFitTally& t, double limit) {
  MisfitPattern m;
  const std::vector<int> ps = t.placements();
  const size_t nc = t.names().size();
  auto byRatio = [](std::vector<std::pair<double, size_t>>& v) {
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  };
  // One placement against the others.
  int worst = -1;
  double worst_r = 0, others_r = 0;
  for (int p : ps) {
    const double r = t.placementRatio(p);
    if (r > worst_r)
      others_r = std::max(others_r, worst_r), worst_r = r, worst = p;
    else
      others_r = std::max(others_r, r);
  }
  if (worst_r <= limit) {
    m.where = gateFmt("no view is over %.1f× the detector's σ", limit);
    return m;
  }
  if (ps.size() >= 2 && worst_r > 3 * std::max(others_r, 1.0)) {
    m.kind = MisfitPattern::Placement;
    m.placement = worst;
    std::vector<std::pair<double, size_t>> cams;
    for (size_t c = 0; c < nc; ++c)
      if (const double r = t.viewRatio(c, worst); r > limit) cams.push_back({r, c});
    byRatio(cams);
    m.where = "in placement " + std::to_string(worst + 1) + " (";
    for (size_t k = 0; k < cams.size(); ++k) {
      m.cameras.push_back(cams[k].second);
      m.where += (k ? ", " : "") + t.names()[cams[k].second] + gateFmt(" %.0f×", cams[k].first);
    }
    m.where += gateFmt("); every other placement ≤ %.1f×", others_r);
    return m;
  }
  // Cameras whose every view is over the limit, the others' views under it.
  std::vector<std::pair<double, size_t>> bad;
  double rest = 0;
  for (size_t c = 0; c < nc; ++c) {
    double lo = INFINITY;
    for (int p : ps)
      if (const double r = t.viewRatio(c, p); r > 0) lo = std::min(lo, r);
    if (lo > limit && std::isfinite(lo))
      bad.push_back({t.cameraRatio(c), c});
    else
      rest = std::max(rest, t.cameraRatio(c));
  }
  byRatio(bad);
  for (const auto& b : bad) m.cameras.push_back(b.second);
  // Standing out: the other cameras well under the named ones (a joint fit spreads a camera's
  // misfit over its neighbours, so they need not be under the limit).
  if (!bad.empty() && bad.size() < nc && rest < 0.6 * bad.back().first) {
    m.kind = MisfitPattern::Cameras;
    m.where = "in every placement of camera";
    for (size_t k = 0; k < bad.size(); ++k)
      m.where += (k                ? (k + 1 == bad.size() ? " and " : ", ")
                  : bad.size() > 1 ? "s "
                                   : " ") +
                 t.names()[bad[k].second] + gateFmt(" (%.1f×)", bad[k].first);
    m.where += gateFmt("; the other cameras ≤ %.1f×", rest);
    return m;
  }
  m.kind = MisfitPattern::Scene;
  m.where = "over the whole scene (camera";
  for (size_t c = 0; c < nc; ++c)
    m.where += (c        ? ", "
                : nc > 1 ? "s "
                         : " ") +
               t.names()[c] + gateFmt(" %.1f×", t.cameraRatio(c));
  double lo = INFINITY, hi = 0;
  for (int p : ps) lo = std::min(lo, t.placementRatio(p)), hi = std::max(hi, t.placementRatio(p));
  m.where += gateFmt("; placements %.1f–%.1f×)", lo, hi);
  return m;
}

bool intrinsicsShiftFinding(const std::string& camera, const std::array<double, 10>& sh,
                            double max_shift_sigma, GateFinding& out, double& worst) {
  std::string list;
  worst = 0;
  for (size_t i = 0; i < sh.size(); ++i)
    if (std::abs(sh[i]) > max_shift_sigma) {
      list += std::string(list.empty() ? "" : ", ") + kIntrinsicNames[i] + " " +
              gateFmt("%+.1fσ", sh[i]);
      worst = std::max(worst, std::abs(sh[i]));
    }
  if (list.empty()) return false;
  out = {"camera " + camera,
         "the images move its intrinsics far from the given ones (" + list + ")",
         "that its intrinsics file belongs to this camera and lens (not swapped with another "
         "camera's, refocused or re-zoomed since)"};
  return true;
}

void addResidualScaleFindings(ModelFitGate& g, double limit, const std::string& check) {
  std::vector<const ModelFitGate::Camera*> bad;
  for (const auto& c : g.cameras)
    if (c.chi2_ratio > limit) bad.push_back(&c);
  std::sort(bad.begin(), bad.end(), [](auto a, auto b) { return a->chi2_ratio > b->chi2_ratio; });
  std::vector<GateFinding> out;
  for (const auto* c : bad)
    out.push_back({"camera " + c->camera,
                   gateFmt("residual scale %.4f px is %.1f× what the detector predicts for its "
                           "centres",
                           c->sigma0_px, c->chi2_ratio),
                   check});
  g.findings.insert(g.findings.end(), out.begin(), out.end());
}

void addSizeFinding(ModelFitGate& g, double size_error, double limit, const std::string& subject,
                    const std::string& what, const std::string& check) {
  if (limit > 0 && std::abs(size_error) > limit)
    g.findings.push_back(
        {subject, gateFmt("the imaged circles are %+.2f %% the size ", 100 * size_error) + what,
         check});
}

std::string imagesFitSentence(double s0, double s0_given) {
  return gateFmt("the images fit (residual scale %.4f px, from %.4f px)", s0, s0_given);
}

IntrinsicsCovariance wideIntrinsicsPrior() {
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  const double wide[10] = {30, 30, 30, 30, 0, 0.05, 0, 0.01, 0.01, 0};
  for (int i = 0; i < 10; ++i) C(i, i) = wide[i] * wide[i];
  return C;
}

CandidateFit cameraFreedFit(const std::string& camera, const std::string& fit,
                            const CameraIntrinsics& was, const CameraIntrinsics& now,
                            const std::array<double, 10>& shift_sigma) {
  CandidateFit f;
  for (double v : shift_sigma) f.plausibility = std::max(f.plausibility, std::abs(v));
  const double df = 0.5 * (now.fx / was.fx + now.fy / was.fy) - 1;
  f.finding = {"camera " + camera,
               fit + " only when its intrinsics are freed: " +
                   gateFmt("a focal length %+.2f %% of the given (fx %.1f px for %.1f)", 100 * df,
                           now.fx, was.fx) +
                   gateFmt(", centre moved (%+.1f, %+.1f) px", now.cx - was.cx, now.cy - was.cy) +
                   gateFmt(", k1 %+.4f", now.dist.k1 - was.dist.k1),
               "the intrinsics file of this camera (its focal length: refocused, re-zoomed, or "
               "another lens's file)"};
  return f;
}

CandidateFit intrinsicsSwapFit(const std::string& a, const std::string& b, const std::string& fit) {
  CandidateFit f;
  f.how = "exchanged";
  f.finding = {"intrinsics files of cameras " + a + " and " + b,
               fit + " with the two cameras' intrinsics exchanged",
               "the intrinsics file each of them names in session.json (cameras[].intrinsics)"};
  return f;
}

CandidateFit imageSwapFit(const std::string& a, const std::string& b, int placement,
                          const std::string& fit) {
  CandidateFit f;
  f.how = "exchanged";
  f.finding = {
      "images of cameras " + a + " and " + b + " in placement " + std::to_string(placement + 1),
      fit + " with the two images exchanged",
      "the image files of that placement in session.json (placements[].views)"};
  return f;
}

CandidateFit placementLeftOutFit(int placement, const std::string& fit, const std::string& still) {
  CandidateFit f;
  f.fallback = true;
  f.how = "left out";
  f.finding = {"placement " + std::to_string(placement + 1),
               fit + " without it: its views do not fit the other placements",
               "that " + still + " stayed still while it was taken and its images are of it"};
  return f;
}

namespace {

bool sameSize(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height;
}

}  // namespace

std::vector<std::pair<size_t, size_t>> sameSizePairs(const std::vector<CameraIntrinsics>& cams) {
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t i = 0; i < cams.size(); ++i)
    for (size_t j = i + 1; j < cams.size(); ++j)
      if (sameSize(cams[i], cams[j])) out.push_back({i, j});
  return out;
}

std::vector<std::pair<size_t, size_t>> worstViewPairs(const ModelFitTally& tally, int p,
                                                      const std::vector<CameraIntrinsics>& cams) {
  std::vector<std::pair<double, size_t>> worst;
  for (size_t k = 0; k < cams.size(); ++k)
    if (const double r = tally.viewRatio(k, p); r > 0) worst.push_back({r, k});
  std::sort(worst.begin(), worst.end(), [](auto& a, auto& b) { return a.first > b.first; });
  worst.resize(std::min<size_t>(worst.size(), 4));
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t x = 0; x < worst.size(); ++x)
    for (size_t y = x + 1; y < worst.size(); ++y) {
      const size_t i = std::min(worst[x].second, worst[y].second);
      const size_t j = std::max(worst[x].second, worst[y].second);
      if (sameSize(cams[i], cams[j])) out.push_back({i, j});
    }
  return out;
}

std::vector<int> placementsWorstFirst(const ModelFitTally& tally) {
  std::vector<int> order = tally.placements();
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return tally.placementRatio(a) > tally.placementRatio(b); });
  return order;
}

std::string misfitSitsSentence(const MisfitPattern& where) {
  return "; the misfit sits " + where.where;
}

std::optional<GateFinding> nameCulprit(std::vector<CandidateFit> fits,
                                       const std::vector<std::string>& residual_only,
                                       MisfitPattern where) {
  if (std::any_of(fits.begin(), fits.end(), [](const CandidateFit& f) { return !f.fallback; }))
    std::erase_if(fits, [](const CandidateFit& f) { return f.fallback; });
  if (fits.empty()) {
    if (where.kind == MisfitPattern::None) return std::nullopt;
    return GateFinding{"model",
                       "no single input, changed, lets the images fit" + misfitSitsSentence(where),
                       "the inputs of the cameras and placements named"};
  }
  const double best =
      std::min_element(fits.begin(), fits.end(), [](auto& a, auto& b) { return a.s0 < b.s0; })->s0;
  std::vector<const CandidateFit*> tied;
  for (const auto& f : fits)
    if (f.s0 <= 1.05 * best) tied.push_back(&f);
  std::stable_sort(tied.begin(), tied.end(),
                   [](auto a, auto b) { return a->plausibility < b->plausibility; });
  GateFinding out = tied.front()->finding;
  for (size_t k = 1; k < tied.size(); ++k) {
    const std::string& d = tied[k]->finding.detail;
    const size_t colon = d.find(": ");
    out.detail += "; the images fit as well with " + tied[k]->finding.what + " " + tied[k]->how +
                  (colon == std::string::npos ? "" : " (" + d.substr(colon + 2) + ")") +
                  ": both fit, the images cannot tell them apart; check " + tied[k]->finding.check +
                  " too";
  }
  for (const auto& r : residual_only)
    out.detail += "; " + r + ", freed, fits the residuals too but not the imaged circle sizes";
  if (tied.front()->finding.what.rfind("images of", 0) == 0 || tied.front()->fallback)
    where.where = "in that placement: without it the others fit";
  out.detail += misfitSitsSentence(where);
  return out;
}

}  // namespace spancal
