#pragma once
// Intrinsics in OpenCV FileStorage YAML (docs/conventions.md): camera_matrix (3x3),
// distortion_coefficients (4, 5 values; more are refused), image_width, image_height.
#include <filesystem>
#include <string>

#include "calib/core/camera.hpp"

namespace spancal {

// Throws InputError naming the file and the key that is missing or wrong.
CameraIntrinsics loadIntrinsics(const std::filesystem::path& file);
std::string intrinsicsToYaml(const CameraIntrinsics& camera);
void saveIntrinsics(const std::filesystem::path& file, const CameraIntrinsics& camera);

}  // namespace spancal
