#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/io/json_file.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonFile, SyntaxErrorNamesFileLineAndColumn) {
  testing::TempDir dir;
  const auto f = dir.write("bad.json", "{\n  \"a\": 1,\n  \"b\": ,\n}\n");
  const std::string msg = errorOf([&] { readJsonFile(f); });
  EXPECT_NE(msg.find("bad.json:3:"), std::string::npos) << msg;
}

TEST(JsonFile, MissingFileIsAnInputError) {
  const std::string msg = errorOf([] { readJsonFile("/nonexistent/x.json"); });
  EXPECT_NE(msg.find("/nonexistent/x.json"), std::string::npos) << msg;
}

TEST(JsonFile, WrongTypeAndUnknownKeyNameThePath) {
  const nlohmann::json doc = nlohmann::json::parse(R"({"cams": [{"name": 3}], "tpyo": 1})");
  const JsonNode root(doc, "s.json", "");
  std::string msg = errorOf([&] { root.at("cams").at(0).at("name").string(); });
  EXPECT_NE(msg.find("s.json: cams[0].name: expected a string"), std::string::npos) << msg;
  msg = errorOf([&] { root.onlyKeys({"cams"}); });
  EXPECT_NE(msg.find("tpyo: unknown key"), std::string::npos) << msg;
  msg = errorOf([&] { root.at("missing"); });
  EXPECT_NE(msg.find("missing: missing required key"), std::string::npos) << msg;
}

}  // namespace
}  // namespace spancal
