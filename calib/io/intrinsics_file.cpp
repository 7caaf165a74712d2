#include "calib/io/intrinsics_file.hpp"

#include <cmath>

#include <opencv2/core.hpp>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/input_file.hpp"

namespace spancal {

CameraIntrinsics loadIntrinsics(const std::filesystem::path& file) {
  const std::string name = file.string();
  const std::string text = readInputFile(file, kMaxTextFileBytes, "intrinsics file");
  cv::FileStorage fs;
  try {
    if (text.empty() || !fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY |
                                           cv::FileStorage::FORMAT_AUTO))
      throw InputError(name + ": not a readable OpenCV FileStorage file");
  } catch (const cv::Exception& e) {
    throw InputError(name + ": unreadable YAML: " + e.err);
  }
  auto need = [&](const char* key) {
    cv::FileNode n = fs[key];
    if (n.empty()) throw InputError(name + ": missing key '" + key + "'");
    return n;
  };
  // OpenCV reads a string into an int as INT_MAX and a real as rounded: check the type.
  auto side = [&](const char* key) {
    const cv::FileNode n = need(key);
    if (!n.isInt()) throw InputError(name + ": " + key + ": expected an integer number of pixels");
    const int v = static_cast<int>(n);
    if (v <= 0 || v > kMaxImageSide)
      throw InputError(name + ": " + key + ": " + std::to_string(v) + " is outside 1.." +
                       std::to_string(kMaxImageSide));
    return v;
  };
  auto matrix = [&](const char* key) {
    const cv::FileNode n = need(key);
    if (!n.isMap() || n["data"].empty())
      throw InputError(name + ": " + key + ": expected an opencv-matrix");
    // A declared size far beyond the data would be allocated before the data is read.
    for (const char* dim : {"rows", "cols"})
      if (!n[dim].isInt() || static_cast<int>(n[dim]) < 1 || static_cast<int>(n[dim]) > 16)
        throw InputError(name + ": " + key + "." + dim + ": expected an integer 1..16");
    cv::Mat m;
    n >> m;
    if (m.empty() || m.channels() != 1)
      throw InputError(name + ": " + key + ": expected a one-channel matrix");
    m.convertTo(m, CV_64F);
    for (auto it = m.begin<double>(); it != m.end<double>(); ++it)
      if (!std::isfinite(*it)) throw InputError(name + ": " + key + ": a value is not finite");
    return m;
  };
  cv::Mat K, D;
  int width = 0, height = 0;
  try {
    K = matrix("camera_matrix");
    D = matrix("distortion_coefficients");
    width = side("image_width");
    height = side("image_height");
  } catch (const cv::Exception& e) {
    throw InputError(name + ": wrong value type: " + e.err);
  }
  if (K.rows != 3 || K.cols != 3)
    throw InputError(name + ": camera_matrix must be 3x3, got " + std::to_string(K.rows) + "x" +
                     std::to_string(K.cols));
  const int nd = static_cast<int>(D.total());
  if (nd != 4 && nd != 5)
    throw InputError(name +
                     ": distortion_coefficients must hold 4 or 5 values (k1 k2 p1 p2 [k3]), got " +
                     std::to_string(nd));
  if (K.at<double>(1, 0) != 0 || K.at<double>(2, 0) != 0 || K.at<double>(2, 1) != 0 ||
      K.at<double>(2, 2) != 1)
    throw InputError(name + ": camera_matrix must have last row (0 0 1) and K(1,0) = 0");
  CameraIntrinsics c;
  c.fx = K.at<double>(0, 0);
  c.skew = K.at<double>(0, 1);
  c.cx = K.at<double>(0, 2);
  c.fy = K.at<double>(1, 1);
  c.cy = K.at<double>(1, 2);
  const double* d = D.ptr<double>();
  c.dist = {d[0], d[1], d[2], d[3], nd == 5 ? d[4] : 0.0};
  c.width = width;
  c.height = height;
  c.validate(name);
  return c;
}

std::string intrinsicsToYaml(const CameraIntrinsics& c) {
  cv::FileStorage fs("intrinsics.yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << c.width << "image_height" << c.height;
  cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx, c.skew, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  cv::Mat D = (cv::Mat_<double>(1, 5) << c.dist.k1, c.dist.k2, c.dist.p1, c.dist.p2, c.dist.k3);
  fs << "camera_matrix" << K << "distortion_coefficients" << D;
  return fs.releaseAndGetString();
}

void saveIntrinsics(const std::filesystem::path& file, const CameraIntrinsics& c) {
  writeFileAtomically(file, intrinsicsToYaml(c));
}

}  // namespace spancal
