#pragma once
// Intrinsics in OpenCV FileStorage YAML (docs/conventions.md): camera_matrix (3x3),
// distortion_coefficients (4, 5 values; more are refused), image_width, image_height.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/extrinsics.hpp"

namespace spancal {

// Throws InputError naming the file and the key that is missing or wrong.
CameraIntrinsics loadIntrinsics(const std::filesystem::path& file);
std::string intrinsicsToYaml(const CameraIntrinsics& camera);
void saveIntrinsics(const std::filesystem::path& file, const CameraIntrinsics& camera);

// Optional uncertainty of the file's intrinsics (docs/session-format.md): either
// `intrinsics_covariance` (10x10, order fx fy cx cy skew k1 k2 p1 p2 k3, symmetric, positive
// semi-definite) or `intrinsics_sigma` (10 values, 1σ each, uncorrelated). Neither: nullopt.
// Throws InputError naming the file and key when present but malformed.
std::optional<IntrinsicsCovariance> loadIntrinsicsCovariance(const std::filesystem::path& file);
// The YAML of saveIntrinsics with `intrinsics_covariance` appended (what `spancal intrinsics`
// writes).
std::string intrinsicsToYaml(const CameraIntrinsics& camera, const IntrinsicsCovariance& cov);
void saveIntrinsics(const std::filesystem::path& file, const CameraIntrinsics& camera,
                    const IntrinsicsCovariance& cov);

// File name of a camera's refined intrinsics in a session directory:
// intrinsics_refined_<camera>.yaml (characters other than letters, digits, '-', '_', '.'
// replaced by '_').
std::string refinedIntrinsicsFileName(const std::string& camera);
// Writes, atomically, the refined intrinsics of every camera of `solution` whose intrinsics the
// adjustment refined (CameraExtrinsics::intrinsics_refined), with their covariance after the
// adjustment, in the format `spancal intrinsics` writes (so a file can be given back as a
// camera's intrinsics; its covariance then already contains this session's images — use it
// as the prior of a session with other images, not of the same one). Returns the paths.
std::vector<std::filesystem::path> writeRefinedIntrinsics(const std::filesystem::path& dir,
                                                          const ExtrinsicsSolution& solution);

}  // namespace spancal
