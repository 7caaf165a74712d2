#include "daemon/common/revision_files.hpp"

#include <openssl/evp.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>

#include "calib/core/error.hpp"
#include "calib/io/camera_model_file.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

constexpr const char* kChecksumKey = "checksum";
constexpr std::string_view kYamlChecksumLine = "checksum: \"";

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string() + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool isHex64(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string checksumText(std::string_view bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx",
                static_cast<unsigned long long>(fnv1a64(bytes)));
  return buf;
}

std::string sha256Hex(std::string_view bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1 || n != 32)
    throw InputError("SHA-256: OpenSSL's EVP_Digest failed");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < n; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

namespace {

std::string withChecksum(nlohmann::json j) {
  j[kChecksumKey] = checksumText(j.dump());
  return j.dump(2) + "\n";
}

}  // namespace

std::string committedJson(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta) {
  return withChecksum(extrinsicsToJson(s, meta));
}

std::string committedYaml(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta) {
  std::string y = extrinsicsToYaml(s, meta);
  if (y.empty() || y.back() != '\n') y += '\n';
  return y + std::string(kYamlChecksumLine) + checksumText(y) + "\"\n";
}

CommitRecord verifyCommittedJson(const std::string& text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains(kChecksumKey) || !j[kChecksumKey].is_string())
    throw InputError(name + ": no checksum");
  const std::string stored = j[kChecksumKey];
  j.erase(kChecksumKey);
  if (checksumText(j.dump()) != stored)
    throw InputError(name + ": checksum mismatch (the file is damaged or was edited)");
  CommitRecord r;
  try {
    r.revision = j.at("revision").get<int>();
    r.created = j.at("created").get<std::string>();
    r.session_id = j.at("session_id").get<std::string>();
    r.method = j.at("method").get<std::string>();
    if (!j.at("cameras").is_array() || j.at("cameras").empty())
      throw InputError(name + ": no cameras");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": " + e.what());
  }
  r.checksum = stored;
  return r;
}

CommitRecord verifyCommittedYaml(const std::string& text, const std::string& name) {
  const std::size_t at = text.rfind(std::string("\n") + std::string(kYamlChecksumLine));
  if (at == std::string::npos) throw InputError(name + ": no checksum line");
  const std::string body = text.substr(0, at + 1);
  const std::size_t start = at + 1 + kYamlChecksumLine.size();
  const std::size_t end = text.find('"', start);
  if (end == std::string::npos || text.compare(end, std::string::npos, "\"\n") != 0)
    throw InputError(name + ": malformed checksum line");
  const std::string stored = text.substr(start, end - start);
  if (checksumText(body) != stored)
    throw InputError(name + ": checksum mismatch (the file is damaged or was edited)");
  CommitRecord r;
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw InputError(name + ": OpenCV cannot read it");
    if (std::string(fs["format"]) != "spancal-extrinsics")
      throw InputError(name + ": wrong format");
    r.revision = static_cast<int>(fs["revision"]);
    r.created = std::string(fs["created"]);
    r.session_id = std::string(fs["session_id"]);
    r.method = std::string(fs["method"]);
    const cv::FileNode cams = fs["cameras"];
    if (!cams.isSeq() || cams.size() == 0) throw InputError(name + ": no cameras");
    for (const auto& c : cams) {
      cv::Mat T;
      c["T_base_cam"] >> T;
      if (T.rows != 4 || T.cols != 4) throw InputError(name + ": T_base_cam is not 4x4");
    }
  } catch (const cv::Exception& e) {
    throw InputError(name + ": OpenCV: " + e.what());
  }
  r.checksum = stored;
  return r;
}

CommitRecord verifyCommittedFile(const fs::path& file) {
  const std::string text = readAll(file);
  if (file.extension() == ".json") return verifyCommittedJson(text, file.string());
  return verifyCommittedYaml(text, file.string());
}

RevisionContent revisionContent(const ResultRecord& record, const ExtrinsicsMetadata& meta) {
  if (meta.session_id != record.session_id)
    throw InputError("commit refused: the result record is of session '" + record.session_id +
                     "', the revision is written for session '" + meta.session_id + "'");
  const ExtrinsicsSolution& s = record.solution;
  RevisionContent out;
  for (const auto& c : s.cameras) {
    try {
      c.intrinsics.validate("camera '" + c.camera + "'");
    } catch (const InputError& e) {
      throw InputError(std::string("commit refused: the solution does not carry the intrinsics "
                                   "its extrinsics were solved with: ") +
                       e.what());
    }
  }
  const CameraModelMetadata cm{meta.revision, meta.created, meta.session_id, s.base_camera};
  std::vector<std::pair<std::string, std::string>> models;
  // Each camera's entry names its model files, so a reader finds them from the JSON alone.
  nlohmann::json j = extrinsicsToJson(s, meta);
  std::set<std::string> stems;
  for (std::size_t k = 0; k < s.cameras.size(); ++k) {
    const CameraExtrinsics& c = s.cameras[k];
    const std::string stem = cameraModelStem(c.camera);
    if (!stems.insert(stem).second)
      throw InputError("commit refused: two cameras map to the file name " + stem +
                       " (rename one in the configuration)");
    nlohmann::json files{{"opencv", stem + ".yaml"}, {"mrcal", nullptr}};
    models.emplace_back(stem + ".yaml", cameraOpencvYaml(c, cm));
    std::string why;
    if (const auto m = cameraMrcalModel(c, cm, &why)) {
      models.emplace_back(stem + ".cameramodel", *m);
      files["mrcal"] = stem + ".cameramodel";
    } else {
      files["mrcal_omitted"] = why;
      out.notes.push_back("no " + stem + ".cameramodel: " + why);
    }
    j["cameras"][k]["model_files"] = files;
  }
  out.files.emplace_back(kExtrinsicsJson, withChecksum(std::move(j)));
  out.files.emplace_back(kExtrinsicsYaml, committedYaml(s, meta));
  // As writeResultRecord writes it into the session folder.
  out.files.emplace_back(kResultRecordFile, resultRecordToJson(record).dump(1) + "\n");
  out.files.insert(out.files.end(), models.begin(), models.end());
  out.files.emplace_back(kManifestFile, manifestText(out.files));
  return out;
}

std::string manifestText(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string m;
  for (const auto& [name, content] : files) m += sha256Hex(content) + "  " + name + "\n";
  return m;
}

namespace {

// verifyRevisionDir, and the names its SHA256SUMS lists.
CommitRecord verifyRevision(const fs::path& dir, int expect_revision,
                            std::set<std::string>& listed) {
  const fs::path manifest = dir / kManifestFile;
  std::error_code ec;
  if (!fs::is_regular_file(manifest, ec)) throw InputError(manifest.string() + ": missing");
  std::istringstream lines(readAll(manifest));
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    ++n;
    const std::string where = manifest.string() + ":" + std::to_string(n);
    if (line.size() < 67 || line.compare(64, 2, "  ") != 0 || !isHex64(line.substr(0, 64)))
      throw InputError(where + ": not a sha256sum line");
    const std::string name = line.substr(66);
    if (name.find('/') != std::string::npos || name == kManifestFile)
      throw InputError(where + ": '" + name + "' is not a file of this revision");
    if (!fs::is_regular_file(dir / name, ec)) throw InputError(where + ": " + name + " is missing");
    if (sha256Hex(readAll(dir / name)) != line.substr(0, 64))
      throw InputError((dir / name).string() +
                       ": SHA-256 differs from SHA256SUMS (the file is damaged or was edited)");
    listed.insert(name);
  }
  for (const char* need : {kExtrinsicsJson, kExtrinsicsYaml})
    if (!listed.count(need)) throw InputError(manifest.string() + ": does not list " + need);
  const CommitRecord j = verifyCommittedFile(dir / kExtrinsicsJson);
  const CommitRecord y = verifyCommittedFile(dir / kExtrinsicsYaml);
  if (j.revision != y.revision || j.session_id != y.session_id || j.created != y.created)
    throw InputError(dir.string() + ": extrinsics.json and extrinsics.yaml are of two commits");
  if (expect_revision >= 0 && j.revision != expect_revision)
    throw InputError(dir.string() + ": holds revision " + std::to_string(j.revision));
  return j;
}

bool sameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.linearArray() == b.linearArray() && a.dist.asArray() == b.dist.asArray() &&
         a.width == b.width && a.height == b.height;
}

}  // namespace

CommitRecord verifyRevisionDir(const fs::path& dir, int expect_revision) {
  std::set<std::string> listed;
  return verifyRevision(dir, expect_revision, listed);
}

CommittedResult readCommittedResult(const fs::path& dir, int expect_revision) {
  CommittedResult out;
  out.dir = dir;
  std::set<std::string> listed;
  out.commit = verifyRevision(dir, expect_revision, listed);
  const fs::path file = dir / kResultRecordFile;
  if (!listed.count(kResultRecordFile)) {
    RevisionPredatesRecord e(dir.string() + ": revision " + std::to_string(out.commit.revision) +
                             " predates the result record (its SHA256SUMS lists no " +
                             kResultRecordFile +
                             "; an older spancald committed it): calibrate again to commit one");
    e.revision = out.commit.revision;
    throw e;
  }
  out.record = readResultRecord(file);  // names the file and key at fault
  // The manifest says the files are as written; these say they were written together: a
  // record of another session (or another solve) put into the folder, manifest and all, is not
  // this revision's result.
  if (out.record.session_id != out.commit.session_id)
    throw InputError(file.string() + ": the result record of session '" + out.record.session_id +
                     "', not of the revision's session '" + out.commit.session_id +
                     "' (extrinsics.json): the folder mixes two results");
  const ExtrinsicsSolution ext = readExtrinsicsJson(dir / kExtrinsicsJson);
  const ExtrinsicsSolution& rs = out.record.solution;
  if (ext.base_camera != rs.base_camera || ext.cameras.size() != rs.cameras.size())
    throw InputError(file.string() + ": its cameras or base camera are not extrinsics.json's");
  for (std::size_t k = 0; k < rs.cameras.size(); ++k) {
    const CameraExtrinsics &a = rs.cameras[k], &b = ext.cameras[k];
    const std::string what = a.camera != b.camera                             ? "name"
                             : a.T_base_cam.matrix() != b.T_base_cam.matrix() ? "T_base_cam"
                             : !sameIntrinsics(a.intrinsics, b.intrinsics)    ? "intrinsics"
                             : a.intrinsics_refined != b.intrinsics_refined   ? "intrinsics source"
                                                                              : "";
    if (!what.empty())
      throw InputError(file.string() + ": camera '" + a.camera + "': its " + what +
                       " differs from extrinsics.json's: the folder mixes two results");
  }
  return out;
}

fs::path resolveRevisionDir(const fs::path& path) {
  std::error_code ec;
  fs::path p = fs::canonical(path, ec);
  if (ec) throw InputError(path.string() + ": " + ec.message());
  if (fs::is_regular_file(p, ec)) p = p.parent_path();
  if (fs::is_regular_file(p / kManifestFile, ec)) return p;
  // spancald's [output] dir: `current` resolved once.
  const fs::path cur = fs::canonical(p / kCurrentLink, ec);
  if (!ec && fs::is_regular_file(cur / kManifestFile, ec)) return cur;
  throw InputError(path.string() +
                   ": not a committed revision (no SHA256SUMS in it, nor a `current` revision): "
                   "name a revision folder history/rNNNNNN, a file in one, or spancald's "
                   "[output] dir");
}

}  // namespace spancal::daemon
