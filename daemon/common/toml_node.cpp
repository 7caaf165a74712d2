#include "daemon/common/toml_node.hpp"

#include <algorithm>
#include <cmath>

#include "calib/core/error.hpp"

namespace spancal::daemon {

namespace {

const char* typeName(const toml::node* n) {
  if (!n) return "nothing";
  switch (n->type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}

}  // namespace

void TomlNode::fail(const std::string& what) const {
  std::string where = file_;
  const toml::source_position pos = node_ ? node_->source().begin : where_;
  if (pos.line > 0) where += ":" + std::to_string(pos.line);
  throw InputError(where + ": " + (path_.empty() ? std::string("(top level)") : path_) + ": " +
                   what);
}

std::string TomlNode::child(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

bool TomlNode::has(const std::string& key) const {
  const toml::table* t = node_ ? node_->as_table() : nullptr;
  return t && t->contains(key);
}

TomlNode TomlNode::at(const std::string& key) const {
  const toml::table* t = node_ ? node_->as_table() : nullptr;
  if (!t) fail(std::string("expected a table, got ") + typeName(node_));
  const toml::node* n = t->get(key);
  if (!n) fail("missing required key '" + key + "'");
  return TomlNode(n, file_, child(key));
}

std::vector<std::string> TomlNode::keys() const {
  const toml::table* t = node_ ? node_->as_table() : nullptr;
  if (!t) fail(std::string("expected a table, got ") + typeName(node_));
  std::vector<std::string> k;
  for (const auto& [key, value] : *t) k.emplace_back(key.str());
  return k;
}

TomlNode TomlNode::at(std::size_t index) const {
  const toml::array* a = node_ ? node_->as_array() : nullptr;
  if (!a) fail(std::string("expected an array, got ") + typeName(node_));
  if (index >= a->size()) fail("index " + std::to_string(index) + " out of range");
  return TomlNode(a->get(index), file_, path_ + "[" + std::to_string(index) + "]");
}

std::size_t TomlNode::size() const {
  const toml::array* a = node_ ? node_->as_array() : nullptr;
  if (!a) fail(std::string("expected an array, got ") + typeName(node_));
  return a->size();
}

std::string TomlNode::string() const {
  if (!node_ || !node_->is_string()) fail(std::string("expected a string, got ") + typeName(node_));
  const std::string& v = node_->as_string()->get();
  // A NUL ("\u0000") would cut a path short where the system reads it ("a\u0000b" is "a").
  if (const auto at = v.find('\0'); at != std::string::npos)
    fail("contains a NUL byte (\\u0000, character " + std::to_string(at + 1) +
         "); no setting takes one");
  return v;
}

double TomlNode::number() const {
  if (node_ && node_->is_integer()) return static_cast<double>(node_->as_integer()->get());
  if (node_ && node_->is_floating_point()) {
    // TOML has nan and inf literals; no setting of this service means either.
    const double v = node_->as_floating_point()->get();
    if (!std::isfinite(v))
      fail("expected a finite number, got " + std::string(std::isnan(v) ? "nan" : "inf"));
    return v;
  }
  fail(std::string("expected a number, got ") + typeName(node_));
}

std::int64_t TomlNode::integer() const {
  if (!node_ || !node_->is_integer())
    fail(std::string("expected an integer, got ") + typeName(node_));
  return node_->as_integer()->get();
}

bool TomlNode::boolean() const {
  if (!node_ || !node_->is_boolean())
    fail(std::string("expected true or false, got ") + typeName(node_));
  return node_->as_boolean()->get();
}

std::vector<std::string> TomlNode::strings() const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < size(); ++i) out.push_back(at(i).string());
  return out;
}

std::vector<double> TomlNode::numbers() const {
  std::vector<double> out;
  for (std::size_t i = 0; i < size(); ++i) out.push_back(at(i).number());
  return out;
}

std::string TomlNode::stringOr(const std::string& key, const std::string& fallback) const {
  return has(key) ? at(key).string() : fallback;
}
double TomlNode::numberOr(const std::string& key, double fallback) const {
  return has(key) ? at(key).number() : fallback;
}
std::int64_t TomlNode::integerOr(const std::string& key, std::int64_t fallback) const {
  return has(key) ? at(key).integer() : fallback;
}
bool TomlNode::booleanOr(const std::string& key, bool fallback) const {
  return has(key) ? at(key).boolean() : fallback;
}

void TomlNode::onlyKeys(std::initializer_list<const char*> allowed) const {
  const toml::table* t = node_ ? node_->as_table() : nullptr;
  if (!t) fail(std::string("expected a table, got ") + typeName(node_));
  for (const auto& [key, value] : *t) {
    const std::string k(key.str());
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; })) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      TomlNode(&value, file_, child(k), key.source().begin)
          .fail("unknown key '" + k + "' (known here: " + list + ")");
    }
  }
}

}  // namespace spancal::daemon
