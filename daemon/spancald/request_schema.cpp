#include "daemon/spancald/request_schema.hpp"

#include <algorithm>

namespace spancal::daemon {

namespace {

std::string joined(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

const char* typeName(const nlohmann::json& v) {
  switch (v.type()) {
    case nlohmann::json::value_t::null:
      return "null";
    case nlohmann::json::value_t::boolean:
      return "a boolean";
    case nlohmann::json::value_t::string:
      return "a string";
    case nlohmann::json::value_t::array:
      return "an array";
    case nlohmann::json::value_t::object:
      return "an object";
    default:
      return "a number";
  }
}

const CommandSchema* find(const std::string& cmd) {
  for (const auto& s : commandSchemas())
    if (s.cmd == cmd) return &s;
  return nullptr;
}

}  // namespace

const std::vector<CommandSchema>& commandSchemas() {
  static const std::vector<CommandSchema> schemas = {
      {"status", {}},
      {"start", {}},
      {"check", {}},
      {"confirm", {}},
      {"abort", {}},
      {"retry", {}},
      {"commit", {}},
      {"history", {}},
      {"export", {{"format", RequestKey::Type::String, {"yaml", "json", "kalibr"}, "yaml"}}},
      {"watch", {}},
      {"ping", {}},
  };
  return schemas;
}

std::optional<std::string> checkRequest(const nlohmann::json& req) {
  if (!req.is_object() || !req.contains("cmd") || !req["cmd"].is_string())
    return "malformed request: expected an object with a string \"cmd\"";
  const std::string cmd = req["cmd"].get<std::string>();
  const CommandSchema* schema = find(cmd);
  if (!schema) {
    std::vector<std::string> names;
    for (const auto& s : commandSchemas()) names.push_back(s.cmd);
    return "unknown command '" + cmd + "' (" + joined(names, ", ") + ")";
  }
  std::vector<std::string> accepted = {"cmd"};
  for (const auto& k : schema->keys) accepted.push_back(k.key);
  for (const auto& [key, value] : req.items()) {
    if (key == "cmd") continue;
    const auto it = std::find_if(schema->keys.begin(), schema->keys.end(),
                                 [&](const RequestKey& k) { return k.key == key; });
    if (it == schema->keys.end())
      return cmd + ": unknown key '" + key + "' (" + cmd + " takes " +
             (schema->keys.empty() ? std::string("no other key than cmd")
                                   : "only " + joined(accepted, ", ")) +
             ")";
    const std::string accepts =
        it->choices.empty() ? "a string" : "one of " + joined(it->choices, ", ");
    if (!value.is_string())
      return cmd + ": key '" + key + "' must be a string (" + accepts + "), got " + typeName(value);
    const std::string s = value.get<std::string>();
    if (!it->choices.empty() &&
        std::find(it->choices.begin(), it->choices.end(), s) == it->choices.end())
      return cmd + ": " + key + " '" + s + "' is not accepted (" + accepts + ")";
  }
  return std::nullopt;
}

std::string requestString(const nlohmann::json& req, const std::string& key) {
  if (req.contains(key) && req[key].is_string()) return req[key].get<std::string>();
  const auto cmd = req.find("cmd");
  if (cmd == req.end() || !cmd->is_string()) return {};
  if (const CommandSchema* s = find(cmd->get<std::string>()))
    for (const auto& k : s->keys)
      if (k.key == key) return k.fallback;
  return {};
}

}  // namespace spancal::daemon
