#pragma once
// What a GPIO input means to spancald. The config names an input's role as a string
// ("foot_switch", "seated_A", …, docs/daemon.md); it is read into an InputRole once, where the
// config is checked, and the service and the session machine use the kind, not the spelling.
#include <optional>
#include <string>

namespace spancal::daemon {

struct InputRole {
  enum class Kind {
    Start,    // "start": start a calibration session
    Check,    // "check": start a check session (docs/check.md)
    Abort,    // "abort"
    Retry,    // "retry": redo the last shot
    Confirm,  // "foot_switch", "confirm": the target is placed, take the shot
    Seated,   // "seated_<group>": the locating pins of <group> closed their contact (confirm)
  };
  Kind kind = Kind::Confirm;
  std::string group;  // Seated: the pin group

  bool confirms() const { return kind == Kind::Confirm || kind == Kind::Seated; }
};

// The role spelled in the config; nullopt for an unknown spelling.
std::optional<InputRole> parseInputRole(const std::string& role);
// The spellings accepted, for messages: "foot_switch, confirm, start, check, abort,
// retry, seated_<group>".
std::string inputRoleSpellings();

}  // namespace spancal::daemon
