#pragma once
// A test that cannot run here (no network namespace, not root, a tool missing) must not pass
// as a skip where a green run is taken as proof: under CI (the CI environment variable set,
// as .ci/run sets it, and not "false" or "0") it fails, naming what is missing; elsewhere it
// is skipped loudly (tools/test.sh lists every skipped test with its reason at the end).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace spancal::testing {

inline bool underCi() {
  const char* v = std::getenv("CI");
  if (v == nullptr) return false;
  const std::string s = v;
  return !s.empty() && s != "false" && s != "0";
}

}  // namespace spancal::testing

// In a TEST body: fails under CI, else skips; `why` names what is missing and what to do.
#define SPANCAL_CANNOT_RUN(why)                                                         \
  do {                                                                                  \
    const std::string spancal_why_ = (why);                                             \
    if (::spancal::testing::underCi())                                                  \
      GTEST_FAIL() << "CANNOT RUN (CI is set, so this is a failure): " << spancal_why_; \
    std::fprintf(stderr, "\n*** NOT RUN: %s\n*** (with CI=true this test fails)\n\n",   \
                 spancal_why_.c_str());                                                 \
    GTEST_SKIP() << "NOT RUN: " << spancal_why_;                                        \
  } while (false)
