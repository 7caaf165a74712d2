#pragma once
// A parametrised test suite with one temporary directory for all its tests (rendered sessions
// written once per suite: tests/calib/pipeline/test_rod_gate_rigs.cpp, test_line_gate_rigs.cpp).
// Derived: the suite's own class (each suite its own directory).
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "support/temp_dir.hpp"

namespace spancal::testing {

template <class Derived, class Param>
class SuiteDirTest : public ::testing::TestWithParam<Param> {
 protected:
  static void SetUpTestSuite() { dir_ = std::make_unique<TempDir>(); }
  static void TearDownTestSuite() { dir_.reset(); }
  static const std::filesystem::path& suiteDir() { return dir_->path(); }

 private:
  static inline std::unique_ptr<TempDir> dir_;
};

}  // namespace spancal::testing
