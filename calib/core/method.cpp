#include "calib/core/method.hpp"

#include <stdexcept>

namespace spancal {

const std::vector<MethodTraits>& allMethodTraits() {
  static const std::vector<MethodTraits> table = {
      {Method::R,
       "R",
       "circle grid on a rod",
       {"rod_offset_sigma_mm", "plate_scale_sigma", "rod_expansion_per_k", "plate_expansion_per_k"},
       {{"rod offsets", "rod_offset_sigma_mm"}, {"plate scale", "plate_scale_sigma"}},
       {"bar_scale_sigma"},
       "method R has no bar; the plate's scale is plate_scale_sigma, the rod's rod_offset_sigma_mm",
       true,
       false,
       false,
       // Every method-R solution has the rod's pose per placement, shared by its views.
       [](std::string_view) { return true; },
       6,
       3,
       3},
      {Method::L,
       "L",
       "bar",
       {"bar_scale_sigma", "bar_expansion_per_k"},
       {{"bar scale", "bar_scale_sigma"}},
       {"rod_offset_sigma_mm", "plate_scale_sigma"},
       "method L has no rod or plate; the bar's scale is bar_scale_sigma",
       false,
       true,
       true,
       // The joint bundle's bar (P_f, α, β, the display's roll) is shared by a placement's
       // views; the pair-wise scheme repeats the base camera's views per pair, no such split.
       [](std::string_view s) { return s == "L-bundle"; },
       0,
       8,
       2},
  };
  return table;
}

const MethodTraits& methodTraits(Method m) {
  for (const auto& t : allMethodTraits())
    if (t.method == m) return t;
  throw std::logic_error("calibration method " + std::to_string(static_cast<int>(m)) +
                         " is not in the method table");
}

const MethodTraits* methodByName(std::string_view name) {
  for (const auto& t : allMethodTraits())
    if (name == t.name) return &t;
  return nullptr;
}

const MethodTraits* methodOfSolution(std::string_view solution) {
  for (const auto& t : allMethodTraits())
    if (solution.substr(0, std::string_view(t.name).size()) == t.name) return &t;
  return nullptr;
}

std::string methodName(Method m) { return methodTraits(m).name; }

std::vector<std::string> methodNames() {
  std::vector<std::string> names;
  for (const auto& t : allMethodTraits()) names.emplace_back(t.name);
  return names;
}

std::string methodChoices() {
  const auto& all = allMethodTraits();
  std::string s;
  for (std::size_t i = 0; i < all.size(); ++i)
    s += std::string(i == 0 ? "" : i + 1 == all.size() ? " or " : ", ") + "\"" + all[i].name + "\"";
  return s;
}

}  // namespace spancal
