#pragma once
// Reading TOML with errors a person can act on: every failure names the file, the line and
// the key path ("camera[1].intrinsics"). A key the reader does not know is an error, never
// ignored, so a misspelt key cannot silently fall back to a default.
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace spancal::daemon {

class TomlNode {
 public:
  TomlNode(const toml::node* node, std::string file, std::string path,
           toml::source_position where = {})
      : node_(node), file_(std::move(file)), path_(std::move(path)), where_(where) {}

  bool has(const std::string& key) const;
  TomlNode at(const std::string& key) const;  // required
  TomlNode at(std::size_t index) const;
  std::size_t size() const;               // array length; throws if not an array
  std::vector<std::string> keys() const;  // of a table (sorted); throws if not a table
  bool isTable() const { return node_ && node_->is_table(); }
  bool isArray() const { return node_ && node_->is_array(); }
  bool isInteger() const { return node_ && node_->is_integer(); }

  std::string string() const;
  double number() const;  // integer or float
  std::int64_t integer() const;
  bool boolean() const;
  std::vector<std::string> strings() const;
  std::vector<double> numbers() const;

  std::string stringOr(const std::string& key, const std::string& fallback) const;
  double numberOr(const std::string& key, double fallback) const;
  std::int64_t integerOr(const std::string& key, std::int64_t fallback) const;
  bool booleanOr(const std::string& key, bool fallback) const;

  // Throws InputError at the first key outside `allowed`.
  void onlyKeys(std::initializer_list<const char*> allowed) const;
  [[noreturn]] void fail(const std::string& what) const;

  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

 private:
  std::string child(const std::string& key) const;
  const toml::node* node_;
  std::string file_;
  std::string path_;
  toml::source_position where_;
};

}  // namespace spancal::daemon
