#include "calib/io/json_file.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <set>
#include <vector>

#include "calib/core/error.hpp"
#include "calib/io/input_file.hpp"

namespace spancal {

std::string printableBytes(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    }
  }
  return out;
}

namespace {

// Where the parser is, for duplicate-key and depth messages.
struct Frame {
  bool object = false;
  std::set<std::string> keys;
  std::string key;
  std::size_t index = 0;
};

std::string pathOf(const std::vector<Frame>& stack) {
  std::string p;
  for (const auto& f : stack) {
    if (f.object)
      p += (p.empty() ? "" : ".") + f.key;
    else
      p += "[" + std::to_string(f.index) + "]";
  }
  return p.empty() ? "top level" : p;
}

}  // namespace

nlohmann::json parseJsonStrict(const std::string& text, const std::string& name) {
  using E = nlohmann::json::parse_event_t;
  std::vector<Frame> stack;
  auto elementDone = [&] {
    if (!stack.empty() && !stack.back().object) ++stack.back().index;
  };
  const nlohmann::json::parser_callback_t check = [&](int depth, E event, nlohmann::json& parsed) {
    switch (event) {
      case E::object_start:
      case E::array_start:
        if (depth >= kMaxJsonDepth)
          throw InputError(name + ": " + pathOf(stack) + ": nested deeper than " +
                           std::to_string(kMaxJsonDepth) + " levels");
        stack.push_back({event == E::object_start, {}, {}, 0});
        break;
      case E::key: {
        Frame& f = stack.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second)
          throw InputError(name + ": " + pathOf(stack) + ": key given twice");
        break;
      }
      case E::object_end:
      case E::array_end:
        stack.pop_back();
        elementDone();
        break;
      case E::value:
        elementDone();
        break;
    }
    return true;
  };
  // nlohmann ends the input at a NUL byte and ignores what follows ("{...}\0garbage" would
  // parse); JSON text never holds a raw NUL, so one is an error where it stands.
  if (const auto nul = text.find('\0'); nul != std::string::npos) {
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i < nul; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw InputError(name + ":" + std::to_string(line) + ":" + std::to_string(col) +
                     ": invalid JSON: a NUL byte");
  }
  try {
    return nlohmann::json::parse(text, check);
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
    throw InputError(name + ":" + std::to_string(line) + ":" + std::to_string(col) +
                     ": invalid JSON: " + printableBytes(msg));
  } catch (const nlohmann::json::exception& e) {
    // out_of_range.406: a number beyond double's range ("1e999").
    std::string msg = e.what();
    const auto pos = msg.find("] ");
    if (pos != std::string::npos) msg = msg.substr(pos + 2);
    throw InputError(name + ": " + pathOf(stack) + ": invalid JSON: " + printableBytes(msg));
  }
}

nlohmann::json readJsonFile(const std::filesystem::path& file) {
  return parseJsonStrict(readInputFile(file, kMaxJsonFileBytes, "JSON file"), file.string());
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

std::vector<std::string> JsonNode::keys() const {
  if (!value_->is_object()) fail("expected an object");
  std::vector<std::string> k;
  for (const auto& [key, v] : value_->items()) k.push_back(key);
  return k;
}

int JsonNode::integer() const {
  if (!value_->is_number_integer()) fail("expected an integer");
  // get<int>() would wrap a larger value silently.
  const bool fits = value_->is_number_unsigned()
                        ? value_->get<std::uint64_t>() <=
                              static_cast<std::uint64_t>(std::numeric_limits<int>::max())
                        : value_->get<std::int64_t>() >= std::numeric_limits<int>::min() &&
                              value_->get<std::int64_t>() <= std::numeric_limits<int>::max();
  if (!fits) fail("integer out of range");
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
