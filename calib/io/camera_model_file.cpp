#include "calib/io/camera_model_file.hpp"

#include <cctype>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "calib/io/extrinsics_file.hpp"

namespace spancal {

namespace {

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string cameraModelStem(const std::string& camera) {
  std::string n = camera;
  for (char& ch : n)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      ch = '_';
  return "camera_" + n;
}

const char* intrinsicsSource(const CameraExtrinsics& c) {
  return c.intrinsics_refined ? "refined" : "given";
}

Eigen::Matrix<double, 6, 1> rtCamRef(const Pose& T_base_cam) {
  const Pose T_cam_base = T_base_cam.inverse();
  const Eigen::AngleAxisd aa(T_cam_base.rotation());
  Eigen::Matrix<double, 6, 1> rt;
  rt.head<3>() = aa.axis() * aa.angle();
  rt.tail<3>() = T_cam_base.translation();
  return rt;
}

std::string cameraOpencvYaml(const CameraExtrinsics& c, const CameraModelMetadata& meta) {
  const CameraIntrinsics& k = c.intrinsics;
  cv::FileStorage fs("camera.yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "format"
     << "spancal-camera-model"
     << "camera_name" << c.camera << "revision" << meta.revision << "created" << meta.created
     << "session_id" << meta.session_id << "written_by" << writtenBy() << "base_camera"
     << meta.base_camera << "intrinsics_source" << intrinsicsSource(c);
  fs << "image_width" << k.width << "image_height" << k.height;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat D =
      (cv::Mat_<double>(1, 5) << k.dist.k1, k.dist.k2, k.dist.p1, k.dist.p2, k.dist.k3);
  cv::Mat T;
  cv::eigen2cv(Eigen::Matrix4d(c.T_base_cam.matrix()), T);
  fs << "camera_matrix" << K << "distortion_coefficients" << D << "T_base_cam" << T;
  return fs.releaseAndGetString();
}

std::optional<std::string> cameraMrcalModel(const CameraExtrinsics& c,
                                            const CameraModelMetadata& meta, std::string* why) {
  const CameraIntrinsics& k = c.intrinsics;
  if (k.skew != 0) {
    if (why)
      *why = "camera '" + c.camera + "' has skew " + g17(k.skew) +
             " px, which mrcal's LENSMODEL_OPENCV5 cannot express; use " +
             cameraModelStem(c.camera) + ".yaml";
    return std::nullopt;
  }
  const auto rt = rtCamRef(c.T_base_cam);
  std::string m = "# mrcal camera model written by " + writtenBy() + " (docs/output-format.md)\n";
  m += "# camera " + c.camera + ", revision " + std::to_string(meta.revision) + ", session " +
       meta.session_id + ", intrinsics " + intrinsicsSource(c) + "\n";
  m += "# extrinsics = rt_cam_ref: reference = spancal's base frame (camera " + meta.base_camera +
       "), translation in mm\n{\n";
  m += "    'lensmodel': 'LENSMODEL_OPENCV5',\n";
  m += "    # fx fy cx cy k1 k2 p1 p2 k3\n    'intrinsics': [";
  const double v[9] = {k.fx,      k.fy,      k.cx,      k.cy,     k.dist.k1,
                       k.dist.k2, k.dist.p1, k.dist.p2, k.dist.k3};
  for (int i = 0; i < 9; ++i) m += (i ? ", " : " ") + g17(v[i]);
  m += " ],\n    'extrinsics': [";
  for (int i = 0; i < 6; ++i) m += (i ? ", " : " ") + g17(rt(i));
  m += " ],\n    'imagersize': [ " + std::to_string(k.width) + ", " + std::to_string(k.height) +
       " ],\n";
  m += "}\n";
  return m;
}

}  // namespace spancal
