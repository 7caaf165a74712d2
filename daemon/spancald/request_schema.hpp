#pragma once
// The control protocol's one declared schema (docs/daemon.md "Control socket"): every command
// with the keys it takes, their type and the values accepted. A request is checked against it
// before anything acts on it, so a key the service does not know ("revision": -1) is refused,
// never ignored, and a value of the wrong type is refused naming the key and its type instead
// of surfacing a JSON library message.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace spancal::daemon {

struct RequestKey {
  enum class Type { String };  // the only kind of argument any command takes so far
  std::string key;
  Type type = Type::String;
  std::vector<std::string> choices;  // accepted values; empty: any value of the type
  std::string fallback;              // the value when the key is absent
};

struct CommandSchema {
  std::string cmd;
  std::vector<RequestKey> keys;  // besides "cmd"
};

// Every command, in the order the help lists them.
const std::vector<CommandSchema>& commandSchemas();

// nullopt when `req` is an object whose string "cmd" is a known
// command with only known keys of the right type and value; otherwise the refusal, naming the
// command, the key and what is accepted.
std::optional<std::string> checkRequest(const nlohmann::json& req);

// The value of a string key of a request that checkRequest accepted: given or its fallback.
std::string requestString(const nlohmann::json& req, const std::string& key);

}  // namespace spancal::daemon
