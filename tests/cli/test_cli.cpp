// The spancal tool as a user runs it: exit codes, messages, and that a failed solve writes
// no extrinsics file.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "calib/io/extrinsics_file.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

CliRun run(const std::string& args) {
  const std::string cmd = std::string(SPANCAL_CLI) + " " + args + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const CliRun r =
        run("simulate rod --out " + (dir_->path() / "good").string() + " --placements 2 --seed 4");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  // A fresh copy of the good session to break.
  std::filesystem::path copy(const std::string& name) {
    const auto to = dir_->path() / name;
    std::filesystem::copy(dir_->path() / "good", to, std::filesystem::copy_options::recursive);
    return to;
  }
  static bool wroteExtrinsics(const std::filesystem::path& d) {
    return std::filesystem::exists(d / kExtrinsicsJson) ||
           std::filesystem::exists(d / kExtrinsicsYaml);
  }
  static testing::TempDir* dir_;
};
testing::TempDir* Cli::dir_ = nullptr;

TEST_F(Cli, SolvesAndComparesASimulatedSession) {
  const auto d = copy("ok");
  const CliRun solve = run("solve " + d.string());
  ASSERT_EQ(solve.exit_code, 0) << solve.output;
  EXPECT_NE(solve.output.find("reverse calculation"), std::string::npos);
  EXPECT_TRUE(wroteExtrinsics(d));
  const CliRun cmp = run("compare " + d.string() + " --max-translation-mm 0.1");
  EXPECT_EQ(cmp.exit_code, 0) << cmp.output;
}

TEST_F(Cli, MissingSessionDirectory) {
  const CliRun r = run("solve /nonexistent/session");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("/nonexistent/session"), std::string::npos) << r.output;
}

TEST_F(Cli, MissingImageNamesFileAndCameraAndWritesNothing) {
  const auto d = copy("missing-image");
  std::filesystem::remove(d / "images/p001_cam2.png");
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("p001_cam2.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cam2"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, WrongImageSize) {
  const auto d = copy("wrong-size");
  cv::imwrite((d / "images/p000_cam1.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(0)));
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("640x480"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, UnreadableIntrinsicsYaml) {
  const auto d = copy("bad-yaml");
  std::ofstream(d / "cameras/cam2.yaml") << "%YAML:1.0\n---\ncamera_matrix: [[[\n";
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cam2.yaml"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, CameraThatSeesNoTarget) {
  const auto d = copy("no-target");
  for (const char* f : {"images/p000_cam2.png", "images/p001_cam2.png"})
    cv::imwrite((d / f).string(), cv::Mat(1026, 1282, CV_8U, cv::Scalar(60)));
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("camera 'cam2'"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, DegenerateDataIsRefused) {
  // The same image for both placements of the base camera but the rod moved for cam2: the data
  // cannot be explained by one rig, the residual gate refuses it.
  const auto d = copy("inconsistent");
  std::filesystem::copy_file(d / "images/p000_cam1.png", d / "images/p001_cam1.png",
                             std::filesystem::copy_options::overwrite_existing);
  const CliRun r = run("solve " + d.string() + " --max-rms-px 0.5 --no-leave-one-out");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nothing written"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run("simulate rod").exit_code, 2);  // --out missing
  EXPECT_EQ(run("solve").exit_code, 2);         // DIR missing
  EXPECT_EQ(run("simulate rod --out x --cameras 1").exit_code, 2);
}

}  // namespace
}  // namespace spancal
