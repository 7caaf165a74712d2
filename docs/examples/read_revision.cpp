// Reading the calibration spancald committed (docs/output-format.md): one revision, checked
// with its manifest, each camera's model loaded with cv::FileStorage.
//   g++ -std=c++17 read_revision.cpp $(pkg-config --cflags --libs opencv4 libcrypto)
//   ./a.out /var/lib/spancald/extrinsics
// Exit status 0: every file verified and loaded; 1: anything else (the message says what).
#include <openssl/evp.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string sha256Hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("EVP_Digest failed");
  std::string hex;
  char b[3];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", md[i]);
    hex += b;
  }
  return hex;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "/var/lib/spancald/extrinsics";
  try {
    // 1. Resolve `current` once: a commit meanwhile replaces the link, never this folder, so
    //    every file read below belongs to one revision.
    char* real = ::realpath((dir + "/current").c_str(), nullptr);
    if (!real) throw std::runtime_error(dir + "/current: nothing committed yet");
    const std::string rev = real;
    std::free(real);
    // 2. Integrity: every file against SHA256SUMS (what `sha256sum -c SHA256SUMS` checks).
    std::istringstream manifest(readFile(rev + "/SHA256SUMS"));
    std::string line;
    std::vector<std::string> cameras;
    while (std::getline(manifest, line)) {
      const std::string hash = line.substr(0, 64), name = line.substr(66);
      if (sha256Hex(readFile(rev + "/" + name)) != hash)
        throw std::runtime_error(rev + "/" + name + ": damaged (SHA-256 differs)");
      if (name.rfind("camera_", 0) == 0 && name.size() > 5 &&
          name.compare(name.size() - 5, 5, ".yaml") == 0)
        cameras.push_back(name);
    }
    std::printf("revision %s verified\n", rev.c_str());
    // 3. Each camera alone: the intrinsics its extrinsics were solved with, and T_base_cam.
    for (const auto& name : cameras) {
      cv::FileStorage fs(rev + "/" + name, cv::FileStorage::READ);
      cv::Mat K, D, T;
      fs["camera_matrix"] >> K;
      fs["distortion_coefficients"] >> D;
      fs["T_base_cam"] >> T;
      if (K.rows != 3 || D.total() != 5 || T.rows != 4)
        throw std::runtime_error(name + ": incomplete");
      std::printf("%s (%s): fx %.17g fy %.17g cx %.17g cy %.17g k1 %.17g t %.17g %.17g %.17g mm\n",
                  std::string(fs["camera_name"]).c_str(),
                  std::string(fs["intrinsics_source"]).c_str(), K.at<double>(0, 0),
                  K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2), D.at<double>(0),
                  T.at<double>(0, 3), T.at<double>(1, 3), T.at<double>(2, 3));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "read_revision: %s\n", e.what());
    return 1;
  }
  return 0;
}
