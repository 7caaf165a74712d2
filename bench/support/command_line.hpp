#pragma once
// The command line of a study program: `--name value` options, `--name` switches and, in order,
// positional arguments, each bound to the variable that holds its default. What a study cannot
// use is an error, not a silent default: an unknown option ("unknown option X"), an option
// without its value, a value that is not a whole number (or not a number), or more positional
// arguments than the study takes. parse() prints the reason on stderr; the study then exits
// with code 2.
#include <functional>
#include <string>
#include <vector>

namespace spancal::study {

// Whole-string conversions (no trailing characters, in range); false otherwise. A list is
// comma-separated ("2,8,20") and not empty.
bool parseValue(const std::string& text, int& value);
bool parseValue(const std::string& text, unsigned long& value);
bool parseValue(const std::string& text, double& value);
bool parseValue(const std::string& text, std::string& value);
bool parseValue(const std::string& text, std::vector<int>& values);
bool parseValue(const std::string& text, std::vector<double>& values);

class CommandLine {
 public:
  // `--name value`; T: any type parseValue takes.
  template <typename T>
  CommandLine& option(const std::string& name, T& value) {
    named_.push_back({name, setter(value), true});
    return *this;
  }
  // `--name` alone sets value to true.
  CommandLine& flag(const std::string& name, bool& value);
  // The next positional argument.
  template <typename T>
  CommandLine& positional(const std::string& name, T& value) {
    positional_.push_back({name, setter(value), true});
    return *this;
  }

  // argv[1..argc); false (reason printed) on the first argument it cannot use.
  bool parse(int argc, char** argv) const;

 private:
  // Stores `text` in the bound variable; false when it is not a value of that variable's type.
  using Setter = std::function<bool(const std::string& text)>;
  template <typename T>
  static Setter setter(T& value) {
    return [&value](const std::string& text) { return parseValue(text, value); };
  }
  struct Named {
    std::string name;
    Setter set;
    bool takes_value = true;
  };
  std::vector<Named> named_;
  std::vector<Named> positional_;
};

}  // namespace spancal::study
