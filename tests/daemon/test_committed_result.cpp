// Issue 19 item 1: a committed revision holds its result record (solution.json, listed in
// SHA256SUMS), and readCommittedResult is the one reader of it. It returns the record committed;
// it refuses a record edited after the commit (naming the file), and one of another session or
// another solve put into the folder with a manifest to match; a revision committed before the
// record is said to predate it. history, the Kalibr export and the rig check read through it.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "calib/core/error.hpp"
#include "daemon/common/check_run.hpp"
#include "daemon/common/commit_store.hpp"
#include "daemon/spancald/service.hpp"
#include "solution_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;
using spancal::testing::TempDir;
using spancal::testing::testRecord;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

// SHA256SUMS written again for the files it lists, less `drop`: what someone who swaps a file
// and covers it up does (or an older spancald wrote, for drop = solution.json).
void rewriteManifest(const fs::path& dir, const std::string& drop = "") {
  std::istringstream lines(slurp(dir / kManifestFile));
  std::vector<std::pair<std::string, std::string>> files;
  for (std::string line; std::getline(lines, line);) {
    const std::string name = line.substr(66);
    if (name != drop) files.emplace_back(name, slurp(dir / name));
  }
  if (!drop.empty()) fs::remove(dir / drop);
  spit(dir / kManifestFile, manifestText(files));
}

int sha256sumCheck(const fs::path& dir) {
  return std::system(
      ("cd '" + dir.string() + "' && sha256sum --quiet -c SHA256SUMS >/dev/null 2>&1").c_str());
}

std::string refusal(const fs::path& dir) {
  try {
    readCommittedResult(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CommittedResult, TheRevisionHoldsTheRecordAndTheReaderReturnsIt) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  const ResultRecord committed = testRecord(1, "one");
  store.commit(committed);
  const fs::path rev = store.revisionDir(1);
  EXPECT_NE(slurp(rev / kManifestFile).find("  solution.json\n"), std::string::npos);
  const CommittedResult c = readCommittedResult(rev, 1);
  EXPECT_EQ(c.commit.revision, 1);
  EXPECT_EQ(c.commit.session_id, "one");
  // The record whole, number for number.
  EXPECT_EQ(resultRecordToJson(c.record).dump(), resultRecordToJson(committed).dump());
  // Every way a reader names the revision resolves to its folder.
  const fs::path canon = fs::canonical(rev);
  EXPECT_EQ(resolveRevisionDir(rev), canon);
  EXPECT_EQ(resolveRevisionDir(rev / kResultRecordFile), canon);
  EXPECT_EQ(resolveRevisionDir(dir.path()), canon);                    // the [output] dir
  EXPECT_EQ(resolveRevisionDir(dir.path() / kExtrinsicsJson), canon);  // its link
  EXPECT_THROW(resolveRevisionDir(dir.path() / "history"), InputError);
  // A record of another session is not written as this revision's.
  ExtrinsicsMetadata meta{"two", "2026-01-01T00:00:00Z", 2};
  EXPECT_THROW(revisionContent(committed, meta), InputError);
}

TEST(CommittedResult, AnEditedRecordIsRefusedNamingTheFile) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(testRecord(1, "one"));
  const fs::path rev = store.revisionDir(1);
  std::string text = slurp(rev / kResultRecordFile);
  const auto at = text.find("\"rms_px\": 0.04");
  ASSERT_NE(at, std::string::npos) << text.substr(0, 400);
  text[at + 13] = '5';  // 0.04 -> 0.05: still a valid record
  spit(rev / kResultRecordFile, text);
  EXPECT_NO_THROW(readResultRecord(rev / kResultRecordFile));
  const std::string why = refusal(rev);
  EXPECT_NE(why.find("solution.json: SHA-256 differs from SHA256SUMS"), std::string::npos) << why;
  EXPECT_NE(sha256sumCheck(rev), 0);
  EXPECT_FALSE(store.currentOrNone()) << "the revision no longer verifies";
}

TEST(CommittedResult, ARecordOfAnotherSessionOrSolveIsRefusedEvenWithAMatchingManifest) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(testRecord(1, "one"));
  store.commit(testRecord(2, "two"));
  const fs::path r2 = store.revisionDir(2);
  // Revision 1's record in revision 2's folder, the manifest made to match.
  fs::copy_file(store.revisionDir(1) / kResultRecordFile, r2 / kResultRecordFile,
                fs::copy_options::overwrite_existing);
  rewriteManifest(r2);
  ASSERT_EQ(sha256sumCheck(r2), 0) << "the manifest matches: only the reader can tell";
  std::string why = refusal(r2);
  EXPECT_NE(why.find(r2.string() + "/solution.json: the result record of session 'one', not of "
                                   "the revision's session 'two'"),
            std::string::npos)
      << why;
  // The same session's name on another solve's numbers.
  spit(r2 / kResultRecordFile, resultRecordToJson(testRecord(7, "two")).dump(1) + "\n");
  rewriteManifest(r2);
  why = refusal(r2);
  EXPECT_NE(why.find("solution.json: camera 'cam2': its T_base_cam differs from extrinsics.json's"),
            std::string::npos)
      << why;
}

TEST(CommittedResult, ARevisionFromBeforeTheRecordIsSaidToPredateItEverywhere) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(testRecord(1, "one"));
  const fs::path rev = store.revisionDir(1);
  rewriteManifest(rev, kResultRecordFile);  // as an older spancald committed it
  ASSERT_TRUE(store.currentOrNone()) << "its files still verify";
  try {
    readCommittedResult(rev);
    ADD_FAILURE() << "read a revision without a record";
  } catch (const RevisionPredatesRecord& e) {
    EXPECT_EQ(e.revision, 1);
    EXPECT_NE(std::string(e.what()).find("revision 1 predates the result record"),
              std::string::npos)
        << e.what();
  }
  // history lists it, without figures, and says why.
  const nlohmann::json h = historyJson(store);
  ASSERT_EQ(h.size(), 1u) << h.dump();
  EXPECT_EQ(h[0]["verified"], true);
  EXPECT_EQ(h[0]["record"], false);
  EXPECT_EQ(h[0]["session_id"], "one");
  EXPECT_NE(h[0].value("note", "").find("predates the result record"), std::string::npos);
  EXPECT_FALSE(h[0].contains("cameras")) << h.dump();
  // The rig check refuses it, saying so.
  Session check;
  check.id = "check-1";
  check.dir = dir.path() / "check-1";
  const CheckRun run = runCheckSession(check, rev, 1, CheckConfig{});
  EXPECT_FALSE(run.ok);
  EXPECT_NE(run.error.find("check refused: "), std::string::npos) << run.error;
  EXPECT_NE(run.error.find("revision 1 predates the result record"), std::string::npos)
      << run.error;
  EXPECT_EQ(run.status.value("verdict", ""), "failed");
}

TEST(CommittedResult, HistoryAndTheKalibrExportGiveTheRecordsNumbers) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(testRecord(1, "one"));
  store.commit(testRecord(2, "two"));
  const ResultRecord rec = readCommittedResult(store.revisionDir(2), 2).record;
  const nlohmann::json h = historyJson(store);
  ASSERT_EQ(h.size(), 2u);
  const nlohmann::json& e = h[0];
  EXPECT_EQ(e["revision"], 2);
  EXPECT_EQ(e["record"], true);
  EXPECT_EQ(e["session_id"], "two");
  EXPECT_EQ(e["method"], rec.solution.method);
  EXPECT_EQ(e["solved"], rec.created);
  ASSERT_EQ(e["cameras"].size(), 3u) << e.dump();
  for (std::size_t k = 0; k < 3; ++k) {
    const CameraExtrinsics& c = rec.solution.cameras[k];
    const nlohmann::json& j = e["cameras"][k];
    EXPECT_EQ(j["name"], c.camera);
    EXPECT_EQ(j["intrinsics"], c.intrinsics_refined ? "refined" : "given");
    if (c.camera == rec.solution.base_camera) {
      EXPECT_EQ(j.value("base", false), true);
      continue;
    }
    const CameraSigma s = cameraSigma(c);
    EXPECT_EQ(j["sigma_translation_mm"].get<double>(), s.translation_mm);
    EXPECT_EQ(j["sigma_rotation_arcsec"].get<double>(), s.rotation_arcsec);
  }
  EXPECT_EQ(e["cameras"][1]["intrinsics"], "refined");  // the fixture refines cam2's

  // Kalibr: every camera's intrinsics, printed to 17 digits, are the record's exactly.
  const std::string y = kalibrCamchain(rec.solution);
  const std::regex re("intrinsics: \\[([^,]+), ([^,]+), ([^,]+), ([^\\]]+)\\]");
  std::size_t k = 0;
  for (auto it = std::sregex_iterator(y.begin(), y.end(), re); it != std::sregex_iterator();
       ++it, ++k) {
    ASSERT_LT(k, rec.solution.cameras.size()) << y;
    const CameraIntrinsics& K = rec.solution.cameras[k].intrinsics;
    EXPECT_EQ(std::stod((*it)[1]), K.fx);
    EXPECT_EQ(std::stod((*it)[2]), K.fy);
    EXPECT_EQ(std::stod((*it)[3]), K.cx);
    EXPECT_EQ(std::stod((*it)[4]), K.cy);
  }
  EXPECT_EQ(k, rec.solution.cameras.size()) << y;
  EXPECT_NE(y.find("cam1 = spancal camera 'cam2', intrinsics refined"), std::string::npos) << y;
}

}  // namespace
}  // namespace spancal::daemon
