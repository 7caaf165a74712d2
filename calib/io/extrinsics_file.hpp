#pragma once
// The extrinsics file the measurement software reads (docs/output-format.md): OpenCV
// FileStorage YAML (extrinsics.yaml) and a JSON twin (extrinsics.json) with the same content.
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "calib/core/extrinsics.hpp"

namespace spancal {

inline constexpr const char* kExtrinsicsYaml = "extrinsics.yaml";
inline constexpr const char* kExtrinsicsJson = "extrinsics.json";
inline constexpr int kExtrinsicsFormatVersion = 1;

struct ExtrinsicsMetadata {
  std::string session_id;
  std::string created;  // ISO 8601 UTC
  int revision = 1;     // increases with every commit of the daemon
  // The program that wrote the file ("spancal 0.1.0"); read back as written, empty when absent.
  std::string written_by{};
};

nlohmann::json extrinsicsToJson(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta);
std::string extrinsicsToYaml(const ExtrinsicsSolution& s, const ExtrinsicsMetadata& meta);
// Writes both files into dir, each atomically.
void writeExtrinsics(const std::filesystem::path& dir, const ExtrinsicsSolution& s,
                     const ExtrinsicsMetadata& meta, unsigned mode = 0644);
// Reads extrinsics.json back (T_base_cam and 1-sigma per camera); throws InputError.
ExtrinsicsSolution readExtrinsicsJson(const std::filesystem::path& file,
                                      ExtrinsicsMetadata* meta = nullptr);

std::string utcNowIso8601();
// "spancal <version>": what the files and the report name as their writer.
std::string writtenBy();

}  // namespace spancal
