#include "calib/io/json_file.hpp"

#include <fstream>
#include <sstream>

#include "calib/core/error.hpp"

namespace spancal {

nlohmann::json readJsonFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Translate the byte offset into line and column.
    size_t line = 1, col = 1;
    const size_t end = std::min(text.size(), e.byte > 0 ? e.byte - 1 : 0);
    for (size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string msg = e.what();
    // nlohmann's message starts with "[json.exception.parse_error.101] parse error at ...".
    const auto pos = msg.find("parse error");
    if (pos != std::string::npos) msg = msg.substr(pos);
    throw InputError(file.string() + ":" + std::to_string(line) + ":" + std::to_string(col) +
                     ": invalid JSON: " + msg);
  }
}

void JsonNode::fail(const std::string& what) const {
  throw InputError(file_ + ": " + (path_.empty() ? std::string("top level") : path_) + ": " + what);
}

bool JsonNode::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

JsonNode JsonNode::at(const std::string& key) const {
  if (!value_->is_object()) fail("expected an object");
  const auto it = value_->find(key);
  const std::string child = path_.empty() ? key : path_ + "." + key;
  if (it == value_->end()) JsonNode(*value_, file_, child).fail("missing required key");
  return JsonNode(*it, file_, child);
}

JsonNode JsonNode::at(size_t index) const {
  if (!value_->is_array()) fail("expected an array");
  if (index >= value_->size()) fail("index " + std::to_string(index) + " out of range");
  return JsonNode((*value_)[index], file_, path_ + "[" + std::to_string(index) + "]");
}

size_t JsonNode::size() const {
  if (!value_->is_array()) fail("expected an array");
  return value_->size();
}

std::string JsonNode::string() const {
  if (!value_->is_string()) fail("expected a string");
  return value_->get<std::string>();
}

double JsonNode::number() const {
  if (!value_->is_number()) fail("expected a number");
  return value_->get<double>();
}

int JsonNode::integer() const {
  if (!value_->is_number_integer()) fail("expected an integer");
  return value_->get<int>();
}

bool JsonNode::boolean() const {
  if (!value_->is_boolean()) fail("expected true or false");
  return value_->get<bool>();
}

std::string JsonNode::stringOr(const std::string& key, const std::string& fallback) const {
  return has(key) ? at(key).string() : fallback;
}
double JsonNode::numberOr(const std::string& key, double fallback) const {
  return has(key) ? at(key).number() : fallback;
}
int JsonNode::integerOr(const std::string& key, int fallback) const {
  return has(key) ? at(key).integer() : fallback;
}

void JsonNode::onlyKeys(std::initializer_list<const char*> allowed) const {
  if (!value_->is_object()) fail("expected an object");
  for (const auto& [key, v] : value_->items()) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      JsonNode(v, file_, path_.empty() ? key : path_ + "." + key)
          .fail("unknown key (allowed here: " + list + ")");
    }
  }
}

}  // namespace spancal
