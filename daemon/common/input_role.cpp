#include "daemon/common/input_role.hpp"

namespace spancal::daemon {

std::optional<InputRole> parseInputRole(const std::string& role) {
  using K = InputRole::Kind;
  if (role == "start") return InputRole{K::Start, {}};
  if (role == "check") return InputRole{K::Check, {}};
  if (role == "abort") return InputRole{K::Abort, {}};
  if (role == "retry") return InputRole{K::Retry, {}};
  if (role == "foot_switch" || role == "confirm") return InputRole{K::Confirm, {}};
  const std::string seated = "seated_";
  if (role.size() > seated.size() && role.compare(0, seated.size(), seated) == 0)
    return InputRole{K::Seated, role.substr(seated.size())};
  return std::nullopt;
}

std::string inputRoleSpellings() {
  return "foot_switch, confirm, start, check, abort, retry, seated_<group>";
}

}  // namespace spancal::daemon
