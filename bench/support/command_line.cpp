#include "bench/support/command_line.hpp"

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace spancal::study {

bool parseValue(const std::string& text, int& value) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || v < INT_MIN || v > INT_MAX) return false;
  value = static_cast<int>(v);
  return true;
}

bool parseValue(const std::string& text, unsigned long& value) {
  char* end = nullptr;
  errno = 0;
  const unsigned long v = std::strtoul(text.c_str(), &end, 10);
  if (text.empty() || text[0] == '-' || *end != '\0' || errno == ERANGE) return false;
  value = v;
  return true;
}

bool parseValue(const std::string& text, double& value) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE) return false;
  value = v;
  return true;
}

bool parseValue(const std::string& text, std::string& value) {
  value = text;
  return true;
}

namespace {

template <typename T>
bool parseList(const std::string& text, std::vector<T>& values) {
  std::vector<T> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    T x{};
    if (!parseValue(item, x)) return false;
    v.push_back(x);
  }
  if (v.empty()) return false;
  values = v;
  return true;
}

}  // namespace

bool parseValue(const std::string& text, std::vector<int>& values) {
  return parseList(text, values);
}

bool parseValue(const std::string& text, std::vector<double>& values) {
  return parseList(text, values);
}

CommandLine& CommandLine::flag(const std::string& name, bool& value) {
  named_.push_back({name,
                    [&value](const std::string&) {
                      value = true;
                      return true;
                    },
                    false});
  return *this;
}

bool CommandLine::parse(int argc, char** argv) const {
  size_t next_positional = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    // "--name" is an option; anything else (a number, "-0.5", a list) a positional argument.
    if (a.rfind("--", 0) == 0) {
      const Named* o = nullptr;
      for (const auto& n : named_)
        if (n.name == a) o = &n;
      if (!o) {
        std::fprintf(stderr, "unknown option %s\n", a.c_str());
        return false;
      }
      if (!o->takes_value) {
        o->set("");
        continue;
      }
      if (i + 1 >= argc) {
        std::fprintf(stderr, "option %s needs a value\n", a.c_str());
        return false;
      }
      const std::string v = argv[++i];
      if (!o->set(v)) {
        std::fprintf(stderr, "option %s: cannot use \"%s\" as its value\n", a.c_str(), v.c_str());
        return false;
      }
      continue;
    }
    if (next_positional >= positional_.size()) {
      if (positional_.empty())
        std::fprintf(stderr, "unknown option %s\n", a.c_str());
      else
        std::fprintf(stderr, "unexpected argument %s (takes %zu positional arguments)\n", a.c_str(),
                     positional_.size());
      return false;
    }
    const Named& p = positional_[next_positional++];
    if (!p.set(a)) {
      std::fprintf(stderr, "argument %s: cannot use \"%s\"\n", p.name.c_str(), a.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace spancal::study
