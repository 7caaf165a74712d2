#include "calib/io/session.hpp"

#include <opencv2/imgcodecs.hpp>
#include <set>
#include <stdexcept>
#include <utility>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/input_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/method_parts.hpp"
#include "calib/io/spec_reader.hpp"

namespace spancal {

namespace {

// An integer key bounded to [lo, hi]: a count read from a file sizes allocations and loops.
int boundedInt(const JsonNode& t, const std::string& key, int fallback, int lo, int hi) {
  if (!t.has(key)) return fallback;
  const int v = t.at(key).integer();
  if (v < lo || v > hi)
    t.at(key).fail(std::to_string(v) + " is outside " + std::to_string(lo) + ".." +
                   std::to_string(hi));
  return v;
}

// A path inside the session folder: relative, no "..", so a session names only its own files.
std::filesystem::path insidePath(const JsonNode& n) {
  const std::filesystem::path p = n.string();
  if (p.empty() || p.is_absolute()) n.fail("expected a path relative to the session folder");
  for (const auto& part : p)
    if (part == "..") n.fail("'..' is not allowed: the file must be inside the session folder");
  return p;
}

}  // namespace

CircleGridTargetConfig parseCircleGridTarget(const JsonNode& t) {
  return spec::readCircleGridTarget(t);
}

nlohmann::json barTargetToJson(const BarTargetConfig& c) {
  nlohmann::json j{
      {"type", "bar"},
      {"num_points", c.num_points},
      {"spacing_mm", c.spacing_mm},
      {"diameter_mm", c.diameter_mm},
      {"marker_diameter_mm", c.marker_diameter_mm},
      {"polarity", c.polarity == Polarity::WhiteOnBlack ? "white_on_black" : "black_on_white"}};
  j["marker_points"] = nlohmann::json::array();
  for (int id : c.marker_ids) j["marker_points"].push_back(id + 1);
  j["camera_ranges"] = nlohmann::json::object();
  for (const auto& [camera, r] : c.camera_ranges)
    j["camera_ranges"][camera] = {r.first + 1, r.last + 1};
  return j;
}

nlohmann::json tolerancesToJson(const SessionTolerances& t, Method m) {
  nlohmann::json is = nlohmann::json::object();
  for (size_t i = 0; i < spec::kIntrinsicsSigmaKeys.size(); ++i)
    if (t.intrinsics_sigma[i] > 0) is[spec::kIntrinsicsSigmaKeys[i]] = t.intrinsics_sigma[i];
  nlohmann::json j{{"intrinsics_sigma", is},
                   {"temperature_difference_k", t.temperature_difference_k},
                   {"temperature_sigma_k", t.temperature_sigma_k}};
  // The method's own inputs only: readTolerances refuses a 1σ for what the method has not.
  for (const char* key : methodTraits(m).tolerance_keys) j[key] = toleranceValue(t, key);
  return j;
}

double toleranceValue(const SessionTolerances& t, std::string_view key) {
  static const std::pair<const char*, double SessionTolerances::*> fields[] = {
      {"rod_offset_sigma_mm", &SessionTolerances::rod_offset_sigma_mm},
      {"plate_scale_sigma", &SessionTolerances::plate_scale_sigma},
      {"bar_scale_sigma", &SessionTolerances::bar_scale_sigma},
      {"temperature_difference_k", &SessionTolerances::temperature_difference_k},
      {"temperature_sigma_k", &SessionTolerances::temperature_sigma_k},
      {"rod_expansion_per_k", &SessionTolerances::rod_expansion_per_k},
      {"plate_expansion_per_k", &SessionTolerances::plate_expansion_per_k},
      {"bar_expansion_per_k", &SessionTolerances::bar_expansion_per_k}};
  for (const auto& [name, field] : fields)
    if (key == name) return t.*field;
  throw std::logic_error("no tolerance '" + std::string(key) + "'");
}

int Session::cameraIndex(const std::string& name) const {
  for (size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].name == name) return static_cast<int>(i);
  return -1;
}

const SessionCamera& Session::camera(const std::string& name) const {
  const int i = cameraIndex(name);
  if (i < 0) throw InputError("session " + dir.string() + ": unknown camera '" + name + "'");
  return cameras[static_cast<size_t>(i)];
}

namespace {
void readPlacements(const JsonNode& placements, Session& s);
void readFreeViews(const JsonNode& list, Session& s);
}  // namespace

Session loadSession(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / kSessionFile;
  std::error_code ec;
  const bool is_dir = std::filesystem::is_directory(dir, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    throw InputError(dir.string() + ": session directory: " + ec.message());
  if (!is_dir) throw InputError(dir.string() + ": session directory not found");
  const nlohmann::json doc = readJsonFile(file);
  const JsonNode root(doc, file.string(), "");
  root.onlyKeys({"format", "version", "id", "created", "method", "base_camera", "cameras", "target",
                 "rod", "placements", "free_views", "notes", "tolerances"});
  if (root.at("format").string() != "spancal-session")
    root.at("format").fail("expected \"spancal-session\"");
  const int version = root.at("version").integer();
  if (version != kSessionFormatVersion)
    root.at("version").fail("unsupported version " + std::to_string(version) +
                            " (this build reads " + std::to_string(kSessionFormatVersion) + ")");
  Session s;
  s.dir = dir;
  s.id = root.at("id").string();
  s.created = root.stringOr("created", "");
  const std::string method = root.at("method").string();
  const MethodTraits* traits = methodByName(method);
  if (!traits)
    root.at("method").fail("expected " + methodChoices() + ", got \"" + printableBytes(method) +
                           "\"");
  s.method = traits->method;

  // Free views only (issue 24): the intrinsics of each camera, no rod, no partner camera.
  const bool free_only =
      root.has("free_views") && (!root.has("placements") || root.at("placements").size() == 0);
  const JsonNode cams = root.at("cameras");
  if (cams.size() < (free_only ? 1u : 2u))
    cams.fail(free_only ? "no cameras" : "at least 2 cameras are needed");
  if (cams.size() > static_cast<size_t>(kMaxSessionCameras))
    cams.fail(std::to_string(cams.size()) + " cameras; at most " +
              std::to_string(kMaxSessionCameras));
  for (size_t i = 0; i < cams.size(); ++i) {
    const JsonNode c = cams.at(i);
    c.onlyKeys({"name", "intrinsics"});
    SessionCamera cam;
    cam.name = c.at("name").string();
    if (s.cameraIndex(cam.name) >= 0) c.at("name").fail("duplicate camera name");
    cam.intrinsics_file = insidePath(c.at("intrinsics"));
    try {
      cam.intrinsics = loadIntrinsics(dir / cam.intrinsics_file);
      cam.intrinsics_covariance = loadIntrinsicsCovariance(dir / cam.intrinsics_file);
    } catch (const InputError& e) {
      throw InputError("camera '" + cam.name + "': " + e.what());
    }
    s.cameras.push_back(cam);
  }
  s.base_camera = root.stringOr("base_camera", s.cameras.front().name);
  if (s.cameraIndex(s.base_camera) < 0)
    root.at("base_camera").fail("unknown camera '" + s.base_camera + "'");

  const spec::KnownCamera known_camera = [&s](const std::string& c) {
    return s.cameraIndex(c) >= 0;
  };
  spec::visitMethod(s.method, [&](auto parts) {
    parts.read(root, s, spec::PartsFormat{true, "groups", !free_only}, known_camera);
  });

  if (root.has("tolerances")) s.tolerances = spec::readTolerances(root.at("tolerances"), s.method);

  if (!free_only) readPlacements(root.at("placements"), s);
  if (root.has("free_views")) readFreeViews(root.at("free_views"), s);
  return s;
}

namespace {

void readPlacements(const JsonNode& placements, Session& s) {
  if (placements.size() == 0) placements.fail("no placements: nothing to solve");
  if (placements.size() > static_cast<size_t>(kMaxPlacements))
    placements.fail(std::to_string(placements.size()) + " placements; at most " +
                    std::to_string(kMaxPlacements));
  std::set<int> indices;
  for (size_t i = 0; i < placements.size(); ++i) {
    const JsonNode p = placements.at(i);
    p.onlyKeys({"index", "views"});
    SessionPlacement placement;
    placement.index = boundedInt(p, "index", static_cast<int>(i), 0, kMaxPlacements - 1);
    if (!indices.insert(placement.index).second)
      p.at("index").fail("placement index " + std::to_string(placement.index) + " given twice");
    const JsonNode views = p.at("views");
    if (views.size() == 0) views.fail("a placement with no views");
    // Method R: one view per camera and pin group; L: one per camera.
    std::set<std::pair<std::string, std::string>> seen;
    if (views.size() > s.cameras.size() * std::max<size_t>(1, s.rod.groups.size()))
      views.fail(spec::visitMethod(s.method, [](auto parts) { return parts.kTooManyViews; }));
    for (size_t k = 0; k < views.size(); ++k) {
      const JsonNode v = views.at(k);
      v.onlyKeys({"camera", "group", "image"});
      SessionView view;
      view.camera = v.at("camera").string();
      if (s.cameraIndex(view.camera) < 0)
        v.at("camera").fail("unknown camera '" + view.camera + "'");
      view.image = insidePath(v.at("image"));
      view.group =
          spec::visitMethod(s.method, [&](auto parts) { return parts.readViewGroup(v, s.rod); });
      if (!seen.insert({view.camera, view.group}).second)
        v.at("camera").fail("camera '" + view.camera + "' twice in this placement" +
                            (view.group.empty() ? "" : " on group '" + view.group + "'"));
      placement.views.push_back(view);
    }
    s.placements.push_back(placement);
  }
}

// After the placements: a free view's image must not be one of theirs.
void readFreeViews(const JsonNode& list, Session& s) {
  if (const char* no = spec::visitMethod(s.method, [](auto parts) { return parts.kNoFreeViews; }))
    list.fail(no);
  if (list.size() > static_cast<size_t>(kMaxFreeViews))
    list.fail(std::to_string(list.size()) + " free views; at most " +
              std::to_string(kMaxFreeViews));
  std::set<std::string> images, placed;
  for (const auto& p : s.placements)
    for (const auto& v : p.views) {
      images.insert(v.image.lexically_normal().string());
      placed.insert(v.camera);
    }
  for (size_t i = 0; i < list.size(); ++i) {
    const JsonNode f = list.at(i);
    f.onlyKeys({"camera", "image"});
    SessionFreeView view;
    view.camera = f.at("camera").string();
    if (s.cameraIndex(view.camera) < 0)
      f.at("camera").fail("free view " + std::to_string(i + 1) + ": unknown camera '" +
                          printableBytes(view.camera) + "'");
    // A free view refines the intrinsics of a camera the placements calibrate; of a camera in
    // no placement it would calibrate nothing the solve reports.
    if (!s.placements.empty() && !placed.count(view.camera))
      f.at("camera").fail("free view " + std::to_string(i + 1) + ": camera '" + view.camera +
                          "' has no placement view (free views join the placements of their "
                          "camera; a session of free views only has no placements)");
    view.image = insidePath(f.at("image"));
    if (!images.insert(view.image.lexically_normal().string()).second)
      f.at("image").fail("free view " + std::to_string(i + 1) + ": image '" + view.image.string() +
                         "' is listed twice in the session");
    s.free_views.push_back(view);
  }
  if (s.placements.empty() && s.free_views.empty())
    list.fail("no placements and no free views: nothing to calibrate");
}

}  // namespace

void requirePlacements(const Session& s) {
  if (!s.placements.empty()) return;
  throw InputError(s.dir.string() + ": the session has no placements, only " +
                   std::to_string(s.free_views.size()) +
                   " free view(s): they calibrate intrinsics (spancal intrinsics --session " +
                   s.dir.string() + " --out DIR), not a rig");
}

nlohmann::json sessionToJson(const Session& s) {
  nlohmann::json j;
  j["format"] = "spancal-session";
  j["version"] = kSessionFormatVersion;
  j["id"] = s.id;
  j["created"] = s.created;
  j["method"] = methodName(s.method);
  j["base_camera"] = s.base_camera;
  for (const auto& c : s.cameras)
    j["cameras"].push_back({{"name", c.name}, {"intrinsics", c.intrinsics_file.string()}});
  spec::visitMethod(s.method, [&](auto parts) { parts.write(s, j); });
  j["placements"] = nlohmann::json::array();
  for (const auto& p : s.placements) {
    nlohmann::json pj{{"index", p.index}, {"views", nlohmann::json::array()}};
    for (const auto& v : p.views) {
      nlohmann::json vj{{"camera", v.camera}, {"image", v.image.string()}};
      spec::visitMethod(s.method, [&](auto parts) { parts.writeViewGroup(v, vj); });
      pj["views"].push_back(vj);
    }
    j["placements"].push_back(pj);
  }
  if (!s.free_views.empty()) {
    j["free_views"] = nlohmann::json::array();
    for (const auto& f : s.free_views)
      j["free_views"].push_back({{"camera", f.camera}, {"image", f.image.string()}});
  }
  if (s.tolerances.given) j["tolerances"] = tolerancesToJson(s.tolerances, s.method);
  return j;
}

void saveSession(const Session& s) {
  std::filesystem::create_directories(s.dir);
  for (const auto& c : s.cameras) {
    const auto path = s.dir / c.intrinsics_file;
    std::filesystem::create_directories(path.parent_path());
    if (c.intrinsics_covariance)
      saveIntrinsics(path, c.intrinsics, *c.intrinsics_covariance);
    else
      saveIntrinsics(path, c.intrinsics);
  }
  writeFileAtomically(s.dir / kSessionFile, sessionToJson(s).dump(2) + "\n");
}

cv::Mat loadViewImage(const Session& s, const std::string& camera,
                      const std::filesystem::path& image) {
  const std::filesystem::path file = s.dir / image;
  const std::string who = file.string() + " (camera '" + camera + "')";
  const std::string bytes =
      readInputFile(file, kMaxImageFileBytes, "image (camera '" + camera + "')");
  if (bytes.empty()) throw InputError(who + ": empty image file");
  cv::Mat img;
  try {
    img = cv::imdecode(
        cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
        cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(who + ": not a readable image: " + e.err);
  }
  if (img.empty()) throw InputError(who + ": not a readable image");
  if (img.channels() != 1 || (img.depth() != CV_8U && img.depth() != CV_16U))
    throw InputError(who + ": expected a one-channel 8- or 16-bit image, got " +
                     std::to_string(img.channels()) + " channels");
  const auto& cam = s.camera(camera).intrinsics;
  if (img.cols != cam.width || img.rows != cam.height)
    throw InputError(who + ": image is " + std::to_string(img.cols) + "x" +
                     std::to_string(img.rows) + " but the camera's intrinsics are for " +
                     std::to_string(cam.width) + "x" + std::to_string(cam.height));
  return img;
}

}  // namespace spancal
