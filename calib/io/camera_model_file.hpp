#pragma once
// One camera's model, as a measurement system loads it alone (docs/output-format.md): the
// intrinsics the extrinsics were solved with (refined by the joint adjustment, or as given)
// and T_base_cam, in two formats:
//   camera_<name>.yaml         OpenCV FileStorage: camera_matrix, distortion_coefficients
//                              (k1 k2 p1 p2 k3), image_width, image_height, T_base_cam (4x4),
//                              intrinsics_source (refined | given); also a valid intrinsics
//                              file for spancal itself (calib/io/intrinsics_file.hpp)
//   camera_<name>.cameramodel  mrcal's format (a Python literal): LENSMODEL_OPENCV5, intrinsics
//                              fx fy cx cy k1 k2 p1 p2 k3, extrinsics = rt_cam_ref (rotation
//                              vector, translation in mm) = the inverse of T_base_cam,
//                              imagersize
// Numbers are printed with 17 significant digits, so both files hold the doubles exactly.
#include <optional>
#include <string>

#include <Eigen/Core>

#include "calib/core/extrinsics.hpp"

namespace spancal {

struct CameraModelMetadata {
  int revision = 0;
  std::string created;
  std::string session_id;
  std::string base_camera;
};

// "camera_<name>" with characters other than letters, digits, '-', '_', '.' replaced by '_'.
std::string cameraModelStem(const std::string& camera);
// "refined" or "given".
const char* intrinsicsSource(const CameraExtrinsics& c);

// mrcal's rt_cam_ref: r (Rodrigues, rad) and t (mm) of T_cam_base = T_base_cam⁻¹.
Eigen::Matrix<double, 6, 1> rtCamRef(const Pose& T_base_cam);

std::string cameraOpencvYaml(const CameraExtrinsics& c, const CameraModelMetadata& meta);
// nullopt with `why` set when mrcal's OpenCV models cannot express the camera exactly (a
// non-zero skew: mrcal has no skew term).
std::optional<std::string> cameraMrcalModel(const CameraExtrinsics& c,
                                            const CameraModelMetadata& meta, std::string* why);

}  // namespace spancal
