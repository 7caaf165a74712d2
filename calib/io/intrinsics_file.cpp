#include "calib/io/intrinsics_file.hpp"

#include <Eigen/Eigenvalues>
#include <cctype>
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

std::optional<IntrinsicsCovariance> loadIntrinsicsCovariance(const std::filesystem::path& file) {
  const std::string name = file.string();
  cv::FileStorage fs;
  try {
    if (!fs.open(name, cv::FileStorage::READ))
      throw InputError(name + ": not a readable OpenCV FileStorage file");
  } catch (const cv::Exception& e) {
    throw InputError(name + ": unreadable YAML: " + e.err);
  }
  const cv::FileNode cn = fs["intrinsics_covariance"], sn = fs["intrinsics_sigma"];
  if (!cn.empty() && !sn.empty())
    throw InputError(name + ": give intrinsics_covariance or intrinsics_sigma, not both");
  if (cn.empty() && sn.empty()) return std::nullopt;
  const char* key = cn.empty() ? "intrinsics_sigma" : "intrinsics_covariance";
  cv::Mat M;
  try {
    (cn.empty() ? sn : cn) >> M;
  } catch (const cv::Exception& e) {
    throw InputError(name + ": " + key + ": wrong value type: " + e.err);
  }
  if (M.empty()) throw InputError(name + ": " + key + ": not a matrix");
  M.convertTo(M, CV_64F);
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  if (cn.empty()) {
    if (M.total() != 10)
      throw InputError(name +
                       ": intrinsics_sigma must hold 10 values (fx fy cx cy skew k1 k2 p1 "
                       "p2 k3), got " +
                       std::to_string(M.total()));
    for (int i = 0; i < 10; ++i) {
      const double s = M.ptr<double>()[i];
      if (!std::isfinite(s) || s < 0)
        throw InputError(name + ": intrinsics_sigma[" + std::to_string(i) +
                         "] must be a finite value >= 0");
      C(i, i) = s * s;
    }
    return C;
  }
  if (M.rows != 10 || M.cols != 10)
    throw InputError(name + ": intrinsics_covariance must be 10x10, got " + std::to_string(M.rows) +
                     "x" + std::to_string(M.cols));
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) C(i, j) = M.at<double>(i, j);
  if (!C.allFinite()) throw InputError(name + ": intrinsics_covariance has a non-finite value");
  if ((C - C.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1e-300, C.cwiseAbs().maxCoeff()))
    throw InputError(name + ": intrinsics_covariance is not symmetric");
  const Eigen::SelfAdjointEigenSolver<IntrinsicsCovariance> es(C);
  if (es.eigenvalues().minCoeff() < -1e-9 * std::max(1e-300, es.eigenvalues().maxCoeff()))
    throw InputError(name + ": intrinsics_covariance is not positive semi-definite");
  return C;
}

std::string intrinsicsToYaml(const CameraIntrinsics& c, const IntrinsicsCovariance& cov) {
  cv::FileStorage fs("intrinsics.yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << c.width << "image_height" << c.height;
  cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx, c.skew, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  cv::Mat D = (cv::Mat_<double>(1, 5) << c.dist.k1, c.dist.k2, c.dist.p1, c.dist.p2, c.dist.k3);
  cv::Mat C(10, 10, CV_64F);
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) C.at<double>(i, j) = cov(i, j);
  fs << "camera_matrix" << K << "distortion_coefficients" << D << "intrinsics_covariance" << C;
  return fs.releaseAndGetString();
}

void saveIntrinsics(const std::filesystem::path& file, const CameraIntrinsics& c,
                    const IntrinsicsCovariance& cov) {
  writeFileAtomically(file, intrinsicsToYaml(c, cov));
}

std::string refinedIntrinsicsFileName(const std::string& camera) {
  std::string n = camera;
  for (char& ch : n)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      ch = '_';
  return "intrinsics_refined_" + n + ".yaml";
}

std::vector<std::filesystem::path> writeRefinedIntrinsics(const std::filesystem::path& dir,
                                                          const ExtrinsicsSolution& solution) {
  std::vector<std::filesystem::path> out;
  for (const auto& c : solution.cameras) {
    if (!c.intrinsics_refined) continue;
    const IntrinsicsCovariance cov =
        0.5 * (c.intrinsics_covariance + c.intrinsics_covariance.transpose());
    out.push_back(dir / refinedIntrinsicsFileName(c.camera));
    saveIntrinsics(out.back(), c.intrinsics, cov);
  }
  return out;
}

}  // namespace spancal
