#pragma once
// Mistakes in the input tolerances, written once for both files that state them: session.json's
// "tolerances" (tests/calib/io/test_session_tolerances.cpp) and spancald.toml's [tolerances]
// (tests/daemon/test_config_tolerances.cpp). One reader (calib/io/spec_reader.hpp) reads both,
// so each mistake must be refused with the same words on both sides.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calib/io/session.hpp"

namespace spancal::testing {

struct ToleranceMistake {
  const char* what;
  Method method;
  const char* toml;  // one line of [tolerances]
  const char* json;  // the same as the "tolerances" object
  const char* expect;
};

inline std::vector<ToleranceMistake> toleranceMistakes() {
  return {
      {"negative", Method::R, "rod_offset_sigma_mm = -0.02", R"({"rod_offset_sigma_mm": -0.02})",
       "tolerances.rod_offset_sigma_mm: must be a finite value >= 0"},
      {"huge", Method::R, "intrinsics_sigma = { fx = 1e300 }",
       R"({"intrinsics_sigma": {"fx": 1e300}})",
       "tolerances.intrinsics_sigma.fx: 1e+300 is above 1000: a 1σ of the focal length"},
      {"huge distortion", Method::R, "intrinsics_sigma = { k1 = 50 }",
       R"({"intrinsics_sigma": {"k1": 50}})", "tolerances.intrinsics_sigma.k1: 50 is above 10"},
      {"percent for relative", Method::R, "plate_scale_sigma = 0.05",
       R"({"plate_scale_sigma": 0.05})",
       "tolerances.plate_scale_sigma: 0.05 is above 0.01: relative (1e-4 is 0.01 %)"},
      {"1e-6/K for 1/K", Method::R, "rod_expansion_per_k = 11.5",
       R"({"rod_expansion_per_k": 11.5})",
       "tolerances.rod_expansion_per_k: 11.5 is above 0.001: a coefficient per kelvin"},
      {"temperature out of range", Method::R, "temperature_difference_k = -150",
       R"({"temperature_difference_k": -150})",
       "tolerances.temperature_difference_k: must be a finite value within ±100 K"},
      {"huge temperature 1σ", Method::R, "temperature_sigma_k = 1e9",
       R"({"temperature_sigma_k": 1e9})", "tolerances.temperature_sigma_k: 1e+09 is above 100"},
      {"wrong type", Method::R, "temperature_sigma_k = \"2\"", R"({"temperature_sigma_k": "2"})",
       "tolerances.temperature_sigma_k: expected a number"},
      {"wrong type in intrinsics", Method::R, "intrinsics_sigma = { cx = true }",
       R"({"intrinsics_sigma": {"cx": true}})",
       "tolerances.intrinsics_sigma.cx: expected a number"},
      {"unknown key", Method::R, "rod_offset_sigma = 0.02", R"({"rod_offset_sigma": 0.02})",
       "tolerances.rod_offset_sigma: unknown key"},
      {"unknown intrinsic", Method::R, "intrinsics_sigma = { k4 = 0.1 }",
       R"({"intrinsics_sigma": {"k4": 0.1}})", "tolerances.intrinsics_sigma.k4: unknown key"},
      {"a bar for method R", Method::R, "bar_scale_sigma = 1e-4", R"({"bar_scale_sigma": 1e-4})",
       "tolerances.bar_scale_sigma: method R has no bar; the plate's scale is plate_scale_sigma"},
      {"a rod for method L", Method::L, "rod_offset_sigma_mm = 0.02",
       R"({"rod_offset_sigma_mm": 0.02})",
       "tolerances.rod_offset_sigma_mm: method L has no rod or plate; the bar's scale is "
       "bar_scale_sigma"},
      {"a plate for method L", Method::L, "plate_scale_sigma = 1e-4",
       R"({"plate_scale_sigma": 1e-4})", "tolerances.plate_scale_sigma: method L has no rod"},
      {"huge bar scale", Method::L, "bar_scale_sigma = 2", R"({"bar_scale_sigma": 2})",
       "tolerances.bar_scale_sigma: 2 is above 0.01"},
  };
}

// Every key stated, as [tolerances] and as "tolerances" (method R).
inline const char* kFullTolerancesToml = R"([tolerances]
rod_offset_sigma_mm = 0.02
plate_scale_sigma = 1e-4
temperature_difference_k = 3.5
temperature_sigma_k = 2
rod_expansion_per_k = 12e-6
plate_expansion_per_k = 23.1e-6
[tolerances.intrinsics_sigma]
fx = 0.3
fy = 0.3
cx = 0.25
cy = 0.25
k1 = 0.001
p1 = 0.0002
p2 = 0.0002
)";
inline const char* kFullTolerancesJson = R"({
  "intrinsics_sigma": {"fx": 0.3, "fy": 0.3, "cx": 0.25, "cy": 0.25, "k1": 0.001, "p1": 0.0002,
                       "p2": 0.0002},
  "rod_offset_sigma_mm": 0.02, "plate_scale_sigma": 1e-4,
  "temperature_difference_k": 3.5, "temperature_sigma_k": 2,
  "rod_expansion_per_k": 12e-6, "plate_expansion_per_k": 23.1e-6})";

inline void expectFullTolerances(const SessionTolerances& t) {
  EXPECT_TRUE(t.given);
  EXPECT_DOUBLE_EQ(t.intrinsics_sigma[0], 0.3);
  EXPECT_DOUBLE_EQ(t.intrinsics_sigma[2], 0.25);
  EXPECT_DOUBLE_EQ(t.intrinsics_sigma[4], 0);  // skew: not stated, held
  EXPECT_DOUBLE_EQ(t.intrinsics_sigma[5], 0.001);
  EXPECT_DOUBLE_EQ(t.intrinsics_sigma[8], 0.0002);
  EXPECT_DOUBLE_EQ(t.rod_offset_sigma_mm, 0.02);
  EXPECT_DOUBLE_EQ(t.plate_scale_sigma, 1e-4);
  EXPECT_DOUBLE_EQ(t.temperature_difference_k, 3.5);
  EXPECT_DOUBLE_EQ(t.temperature_sigma_k, 2);
  EXPECT_DOUBLE_EQ(t.rod_expansion_per_k, 12e-6);
  EXPECT_DOUBLE_EQ(t.plate_expansion_per_k, 23.1e-6);
}

}  // namespace spancal::testing
