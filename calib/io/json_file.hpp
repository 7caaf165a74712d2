#pragma once
// Reading JSON documents with errors a person can act on: parse errors carry the file, line
// and column; missing or mistyped keys carry the file and the key's path
// ("placements[2].views[0].camera").
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace spancal {

// A JSON value together with where it came from, for error messages.
class JsonNode {
 public:
  JsonNode(const nlohmann::json& value, std::string file, std::string path)
      : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

  const nlohmann::json& value() const { return *value_; }
  const std::string& path() const { return path_; }
  bool has(const std::string& key) const;
  JsonNode at(const std::string& key) const;  // required key
  JsonNode at(size_t index) const;
  size_t size() const;                    // array length; throws if not an array
  std::vector<std::string> keys() const;  // of an object (sorted); throws if not an object

  std::string string() const;
  double number() const;
  int integer() const;
  bool boolean() const;

  std::string stringOr(const std::string& key, const std::string& fallback) const;
  double numberOr(const std::string& key, double fallback) const;
  int integerOr(const std::string& key, int fallback) const;

  // Throws InputError if the object has a key outside `allowed` (a misspelt key must not be
  // silently ignored).
  void onlyKeys(std::initializer_list<const char*> allowed) const;

  [[noreturn]] void fail(const std::string& what) const;

 private:
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
};

// Bytes outside printable ASCII shown as \xNN: a message stays valid UTF-8 (it may be sent
// back as JSON) and whole (a NUL would end it) even when it quotes the bytes at fault.
std::string printableBytes(const std::string& s);

// Parses a whole file (a regular file of at most kMaxJsonFileBytes, calib/io/input_file.hpp);
// throws InputError "FILE:LINE:COL: ..." on syntax errors.
nlohmann::json readJsonFile(const std::filesystem::path& file);

// Parses JSON text strictly; `name` (a file, a peer) heads every message. Refused, with the
// key's path: a key given twice in one object (nlohmann would keep the last one silently),
// nesting deeper than kMaxJsonDepth, a number out of double's range ("1e999"), invalid UTF-8.
// The messages are valid UTF-8 whatever the input (bytes shown as \xNN).
nlohmann::json parseJsonStrict(const std::string& text, const std::string& name);

}  // namespace spancal
