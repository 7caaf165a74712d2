#include "calib/check/check_inputs.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "calib/core/intrinsic_names.hpp"

namespace spancal {

namespace {

std::array<double, 10> valuesOf(const CameraIntrinsics& K) {
  const auto l = K.linearArray();
  const auto d = K.dist.asArray();
  return {l[0], l[1], l[2], l[3], l[4], d[0], d[1], d[2], d[3], d[4]};
}

CameraIntrinsics withValue(CameraIntrinsics K, size_t i, double v) {
  double* p[10] = {&K.fx,      &K.fy,      &K.cx,      &K.cy,      &K.skew,
                   &K.dist.k1, &K.dist.k2, &K.dist.p1, &K.dist.p2, &K.dist.k3};
  *p[i] = v;
  return K;
}

bool hasModel(const CameraIntrinsics& K) { return K.fx > 0 && K.fy > 0 && K.width > 0; }

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

double projectionDifferencePx(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  double worst = 0;
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 8; ++j) {
      const Eigen::Vector2d px((a.width - 1) * i / 8.0, (a.height - 1) * j / 8.0);
      worst = std::max(worst, (b.normalisedToPixel(a.pixelToNormalised(px)) - px).norm());
    }
  return worst;
}

CheckIntrinsics checkIntrinsics(const std::vector<NamedCamera>& session,
                                const ExtrinsicsSolution& committed) {
  std::map<std::string, const CameraExtrinsics*> by_name;
  for (const auto& c : committed.cameras) by_name[c.camera] = &c;
  CheckIntrinsics out;
  std::vector<std::string> no_model;
  for (const auto& c : session) {
    out.cameras.push_back(c);
    const auto it = by_name.find(c.name);
    if (it == by_name.end()) continue;
    const CameraIntrinsics& mine = it->second->intrinsics;
    if (!hasModel(mine)) {
      no_model.push_back(c.name);
      continue;
    }
    out.cameras.back().intrinsics = mine;
    const std::string which = it->second->intrinsics_refined ? "refined by the calibration"
                                                             : "as the calibration was given them";
    if (mine.width != c.intrinsics.width || mine.height != c.intrinsics.height) {
      out.notes.push_back(c.name + ": the check session's intrinsics are for a " +
                          std::to_string(c.intrinsics.width) + "×" +
                          std::to_string(c.intrinsics.height) + " image, the committed model (" +
                          which + ") for " + std::to_string(mine.width) + "×" +
                          std::to_string(mine.height) + "; the check uses the committed model");
      continue;
    }
    const double d = projectionDifferencePx(mine, c.intrinsics);
    if (!(d > kIntrinsicsDifferenceTolerancePx)) continue;
    // The parameter whose difference alone moves the image most.
    const auto given = valuesOf(c.intrinsics), used = valuesOf(mine);
    size_t most = 0;
    double most_px = -1;
    for (size_t i = 0; i < 10; ++i) {
      if (given[i] == used[i]) continue;
      const double e = projectionDifferencePx(mine, withValue(mine, i, given[i]));
      if (e > most_px) most = i, most_px = e;
    }
    out.notes.push_back(
        c.name + ": the check session's intrinsics differ from the committed camera model (" +
        which + fmt(") by up to %.3f px in the image (most: ", d) + kIntrinsicNames[most] +
        fmt(" %.6g in the session, %.6g committed, %.3f px alone); the check uses the committed "
            "model, the one its extrinsics were solved with",
            given[most], used[most], most_px));
  }
  if (!no_model.empty())
    out.notes.push_back(joined(no_model) +
                        ": the committed file carries no camera model (written before the "
                        "intrinsics were part of it, or with the intrinsics as given); the check "
                        "uses the check session's intrinsics files, which must be the ones the "
                        "calibration was made with");
  return out;
}

const Eigen::Matrix<double, 6, 6>& committedChangeCovariance(
    const CameraExtrinsics& committed, std::vector<std::string>& marginal_only) {
  if (committed.has_covariance_given_intrinsics) return committed.covariance_given_intrinsics;
  marginal_only.push_back(committed.camera);
  return committed.covariance;
}

std::string marginalCovarianceNote(const std::vector<std::string>& marginal_only) {
  if (marginal_only.empty()) return {};
  return joined(marginal_only) +
         ": the committed file has no covariance given the intrinsics (written before it); the "
         "change is tested against the marginal covariance, which also counts the intrinsics' "
         "uncertainty the check holds fixed: conservative, a small move can be missed — "
         "recalibrate with this version to test against the right one";
}

}  // namespace spancal
