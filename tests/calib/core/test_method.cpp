// The method table (calib/core/method.hpp): names as files write them, refusals of any other
// string, and that the table, the file parts and the registry agree on every method.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "calib/controller/calibration_method.hpp"
#include "calib/core/method.hpp"
#include "calib/io/method_parts.hpp"
#include "calib/io/session.hpp"

namespace spancal {
namespace {

TEST(MethodTable, NamesRoundTripAndListTheChoices) {
  ASSERT_EQ(allMethodTraits().size(), 2u);
  for (const MethodTraits& t : allMethodTraits()) {
    ASSERT_NE(methodByName(t.name), nullptr) << t.name;
    EXPECT_EQ(methodByName(t.name)->method, t.method);
    EXPECT_EQ(methodName(t.method), t.name);
    EXPECT_EQ(&methodTraits(t.method), &t);
  }
  EXPECT_EQ(methodNames(), (std::vector<std::string>{"R", "L"}));
  EXPECT_EQ(methodChoices(), "\"R\" or \"L\"");
}

TEST(MethodTable, AnyOtherNameIsNoMethod) {
  using namespace std::string_literals;
  for (const std::string& bad : {""s, "r"s, "l"s, "RL"s, "R "s, " R"s, "R-joint"s, "R\0"s, "\0R"s,
                                 "L\0"s, "\xff\xfe"s, "\x52\x80"s, std::string(1 << 20, 'R')})
    EXPECT_EQ(methodByName(bad), nullptr) << "'" << bad.substr(0, 8) << "' (" << bad.size() << ")";
}

TEST(MethodTable, SolutionsNameTheirMethod) {
  ASSERT_NE(methodOfSolution("R-joint"), nullptr);
  EXPECT_EQ(methodOfSolution("R-joint")->method, Method::R);
  EXPECT_EQ(methodOfSolution("R-closed-form")->method, Method::R);
  EXPECT_EQ(methodOfSolution("L-bundle")->method, Method::L);
  EXPECT_EQ(methodOfSolution("L-linear")->method, Method::L);
  EXPECT_EQ(methodOfSolution(""), nullptr);
  EXPECT_EQ(methodOfSolution("X-joint"), nullptr);
  EXPECT_EQ(methodOfSolution("\xff"), nullptr);
  // The residual's dof split: every R solution (the rod's pose per placement), L's joint bundle
  // only (the pair-wise scheme repeats the base camera's views per pair).
  EXPECT_TRUE(methodTraits(Method::R).shares_placement_parameters("R-joint"));
  EXPECT_EQ(methodTraits(Method::R).placement_parameters, 6);
  EXPECT_TRUE(methodTraits(Method::L).shares_placement_parameters("L-bundle"));
  EXPECT_FALSE(methodTraits(Method::L).shares_placement_parameters("L-linear"));
  EXPECT_EQ(methodTraits(Method::L).placement_parameters, 0);
}

// The table's tolerance keys are SessionTolerances' own, a method never refuses its own inputs,
// and the three registries hold the same methods.
TEST(MethodTable, AgreesWithTheFilePartsAndTheRegistry) {
  const SessionTolerances t;
  for (const MethodTraits& m : allMethodTraits()) {
    const std::set<std::string> own(m.tolerance_keys.begin(), m.tolerance_keys.end());
    for (const char* key : m.tolerance_keys) EXPECT_NO_THROW(toleranceValue(t, key)) << key;
    for (const ScaleTolerance& s : m.scale_tolerances) EXPECT_TRUE(own.count(s.key)) << s.key;
    for (const char* key : m.refused_tolerances) {
      EXPECT_FALSE(own.count(key)) << key;
      EXPECT_NO_THROW(toleranceValue(t, key)) << key;
    }
    EXPECT_EQ(calibrationMethod(m.method).method(), m.method);
    EXPECT_EQ(spec::visitMethod(m.method, [](auto parts) { return parts.method; }), m.method);
  }
  EXPECT_THROW(toleranceValue(t, "no_such_sigma"), std::logic_error);
  EXPECT_THROW(methodTraits(static_cast<Method>(7)), std::logic_error);
  EXPECT_THROW(calibrationMethod(static_cast<Method>(7)), std::logic_error);
  EXPECT_THROW(spec::visitMethod(static_cast<Method>(7), [](auto parts) { return parts.method; }),
               std::logic_error);
}

}  // namespace
}  // namespace spancal
