#include "calib/rod/rod_problem.hpp"

#include <cmath>
#include <set>

#include "calib/core/error.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {

std::string baseCameraName(const RodInput& input) {
  if (!input.base_camera.empty()) return input.base_camera;
  if (input.cameras.empty()) throw InputError("method R: no cameras given");
  return input.cameras.front().name;
}

bool RodUncertainty::any() const {
  for (const auto& c : intrinsics)
    if (c.diagonal().maxCoeff() > 0) return true;
  for (double s : group_offset_sigma_mm)
    if (s > 0) return true;
  return plate_scale_sigma > 0;
}

bool estimatesIntrinsicsFreely(const RodInput& in, size_t k) {
  if (k < in.uncertainty.intrinsics.size() &&
      in.uncertainty.intrinsics[k].diagonal().maxCoeff() > 0)
    return false;
  for (const FreeView& f : in.free_views)
    if (f.camera == in.cameras.at(k).name) return true;
  return false;
}

namespace {

void validateUncertainty(const RodInput& in) {
  const RodUncertainty& u = in.uncertainty;
  if (!u.intrinsics.empty() && u.intrinsics.size() != in.cameras.size())
    throw InputError("method R: intrinsics uncertainty given for " +
                     std::to_string(u.intrinsics.size()) + " cameras, the session has " +
                     std::to_string(in.cameras.size()));
  for (size_t k = 0; k < u.intrinsics.size(); ++k) {
    const IntrinsicsCovariance& C = u.intrinsics[k];
    if (!C.allFinite() || C.diagonal().minCoeff() < 0)
      throw InputError("camera " + in.cameras[k].name +
                       ": the intrinsics covariance must be finite with a diagonal >= 0");
  }
  if (!u.group_offset_sigma_mm.empty() &&
      u.group_offset_sigma_mm.size() != in.rod.group_offsets_mm.size())
    throw InputError("method R: rod offset 1σ given for " +
                     std::to_string(u.group_offset_sigma_mm.size()) + " groups, the rod has " +
                     std::to_string(in.rod.group_offsets_mm.size()));
  for (size_t g = 0; g < u.group_offset_sigma_mm.size(); ++g) {
    const double s = u.group_offset_sigma_mm[g];
    if (!std::isfinite(s) || s < 0)
      throw InputError("method R: rod group " + std::to_string(g) +
                       ": offset 1σ must be a finite value >= 0");
    if (g == 0 && s > 0)
      throw InputError(
          "method R: the first rod group is the rod frame's origin; its offset 1σ "
          "must be 0 (state the tolerance of the other groups relative to it)");
  }
  if (!std::isfinite(u.plate_scale_sigma) || u.plate_scale_sigma < 0 || u.plate_scale_sigma > 0.1)
    throw InputError("method R: plate scale 1σ must be finite, >= 0 and below 0.1");
}

}  // namespace

std::vector<TargetView> validateRodInput(const RodInput& in) {
  validateUncertainty(in);
  const CircleGridTarget target(in.target);  // throws InputError on a bad target
  if (in.cameras.size() < 2)
    throw InputError("method R: at least 2 cameras are needed, got " +
                     std::to_string(in.cameras.size()));
  if (in.rod.group_offsets_mm.empty()) throw InputError("method R: the rod has no pin groups");
  for (double o : in.rod.group_offsets_mm)
    if (!std::isfinite(o)) throw InputError("method R: a rod group offset is not finite");
  if (!in.rod.direction_target.allFinite() || std::abs(in.rod.direction_target.norm() - 1) > 1e-9)
    throw InputError(
        "method R: the rod direction must be a finite unit vector in the target frame");

  std::map<std::string, int> cam_index;
  for (const auto& c : in.cameras) {
    if (c.name.empty()) throw InputError("method R: a camera has no name");
    if (!cam_index.emplace(c.name, static_cast<int>(cam_index.size())).second)
      throw InputError("method R: camera " + c.name + " is listed twice");
    c.intrinsics.validate("camera " + c.name);
  }
  const std::string base = baseCameraName(in);
  if (!cam_index.count(base)) throw InputError("method R: base camera " + base + " is not listed");
  for (const auto& [name, g] : in.rod.camera_group) {
    if (!cam_index.count(name))
      throw InputError("method R: rod configuration names unknown camera " + name);
    if (g < 0 || g >= static_cast<int>(in.rod.group_offsets_mm.size()))
      throw InputError("method R: camera " + name + " is assigned to group " + std::to_string(g) +
                       ", but the rod has " + std::to_string(in.rod.group_offsets_mm.size()) +
                       " groups");
  }

  std::vector<TargetView> views = in.views;
  std::set<std::pair<int, std::string>> seen;
  std::map<int, std::set<std::string>> placement_cams;
  for (auto& v : views) {
    const std::string who = "camera " + v.camera + ", placement " + std::to_string(v.placement + 1);
    if (!cam_index.count(v.camera)) throw InputError(who + ": unknown camera");
    if (!seen.emplace(v.placement, v.camera).second)
      throw InputError(who + ": two views of the same camera in one placement");
    const auto cg = in.rod.camera_group.find(v.camera);
    if (v.group < 0) {
      if (cg == in.rod.camera_group.end())
        throw InputError(who +
                         ": the view names no rod group and the rod configuration "
                         "assigns none to this camera");
      v.group = cg->second;
    } else if (cg != in.rod.camera_group.end() && cg->second != v.group) {
      throw InputError(who + ": view on group " + std::to_string(v.group) +
                       ", but the rod configuration puts this camera at group " +
                       std::to_string(cg->second));
    }
    if (v.group >= static_cast<int>(in.rod.group_offsets_mm.size()))
      throw InputError(who + ": group " + std::to_string(v.group) + " is not on the rod");
    checkViewObservations(target, v.circles, who);
    placement_cams[v.placement].insert(v.camera);
  }
  std::set<int> free_index;
  for (const FreeView& f : in.free_views) {
    const std::string who = "camera " + f.camera + ", free view " + std::to_string(f.index + 1);
    if (!cam_index.count(f.camera)) throw InputError(who + ": unknown camera");
    if (!free_index.insert(f.index).second)
      throw InputError(who + ": two free views with the same number");
    checkViewObservations(target, f.circles, who);
  }
  for (size_t k = 0; k < in.cameras.size(); ++k) {
    int n = 0;
    for (const FreeView& f : in.free_views) n += f.camera == in.cameras[k].name;
    if (n > 0 && n < kMinFreeViews && estimatesIntrinsicsFreely(in, k))
      throw InputError("camera " + in.cameras[k].name + ": " + std::to_string(n) +
                       " free views and intrinsics without a stated 1σ; their intrinsics are "
                       "estimated from the free views, which needs at least " +
                       std::to_string(kMinFreeViews) + " (or state the intrinsics' 1σ)");
  }
  for (const auto& c : in.cameras) {
    bool any = false;
    for (const auto& v : views) any = any || v.camera == c.name;
    if (!any) throw SolveError("method R: camera " + c.name + " has no views");
  }

  // Connectivity: cameras are linked when they share a placement (the rod relates them).
  std::set<std::string> reached = {base};
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& [p, cams] : placement_cams) {
      bool touches = false;
      for (const auto& c : cams) touches = touches || reached.count(c);
      if (!touches) continue;
      for (const auto& c : cams) grew = reached.insert(c).second || grew;
    }
  }
  for (const auto& c : in.cameras)
    if (!reached.count(c.name))
      throw SolveError("method R: camera " + c.name +
                       " shares no placement chain with the base camera " + base +
                       "; the rod never links them");
  return views;
}

}  // namespace spancal
