#include "calib/io/method_parts.hpp"

namespace spancal::spec {

void RodParts::write(const Session& s, nlohmann::json& j) {
  const auto& g = s.grid;
  j["target"] = {
      {"type", "circle_grid"},
      {"cols", g.cols},
      {"rows", g.rows},
      {"pitch_x_mm", g.pitch_x_mm},
      {"pitch_y_mm", g.pitch_y_mm},
      {"large_diameter_mm", g.large_diameter_mm},
      {"normal_diameter_mm", g.normal_diameter_mm},
      {"small_diameter_mm", g.small_diameter_mm},
      {"plate_margin_mm", g.plate_margin_mm},
      {"polarity", g.polarity == Polarity::WhiteOnBlack ? "white_on_black" : "black_on_white"}};
  if (s.rod.groups.empty()) return;  // a session of free views only has no rod
  const auto& d = s.rod.direction_target;
  j["rod"]["direction_target"] = {d.x(), d.y(), d.z()};
  for (const auto& grp : s.rod.groups)
    j["rod"]["groups"].push_back(
        {{"name", grp.name}, {"offset_mm", grp.offset_mm}, {"cameras", grp.cameras}});
}

nlohmann::json RodParts::configOf(const Session& s) {
  nlohmann::json rod;
  const auto& d = s.rod.direction_target;
  rod["direction_target"] = {d.x(), d.y(), d.z()};
  for (const auto& g : s.rod.groups)
    rod["group"].push_back({{"name", g.name}, {"offset_mm", g.offset_mm}, {"cameras", g.cameras}});
  return {{"method", {{"rod", rod}}}, {"plan", {{"placements", s.placements.size()}}}};
}

nlohmann::json BarParts::configOf(const Session& s) {
  nlohmann::json plan = nlohmann::json::array();
  for (const auto& p : s.placements) {
    nlohmann::json cameras = nlohmann::json::array();
    for (const auto& v : p.views) cameras.push_back(v.camera);
    plan.push_back({{"cameras", cameras}});
  }
  return {{"method", {{"target", barTargetToJson(s.bar)}}}, {"plan", {{"placement", plan}}}};
}

void BarParts::write(const Session& s, nlohmann::json& j) { j["target"] = barTargetToJson(s.bar); }

}  // namespace spancal::spec
