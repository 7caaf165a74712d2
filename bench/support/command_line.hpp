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

class CommandLine {
 public:
  CommandLine& option(const std::string& name, int& value);
  CommandLine& option(const std::string& name, unsigned long& value);
  CommandLine& option(const std::string& name, double& value);
  CommandLine& option(const std::string& name, std::string& value);
  CommandLine& flag(const std::string& name, bool& value);
  CommandLine& positional(const std::string& name, int& value);
  CommandLine& positional(const std::string& name, double& value);
  // A comma-separated list ("2,8,20").
  CommandLine& positional(const std::string& name, std::vector<double>& values);

  // argv[1..argc); false (reason printed) on the first argument it cannot use.
  bool parse(int argc, char** argv) const;

 private:
  // Stores `text` in the bound variable; false when it is not a value of that variable's type.
  using Setter = std::function<bool(const std::string& text)>;
  struct Named {
    std::string name;
    Setter set;
    bool takes_value = true;
  };
  std::vector<Named> named_;
  std::vector<Named> positional_;
};

// Whole-string conversions (no trailing characters, in range); false otherwise.
bool parseNumber(const std::string& text, int& value);
bool parseNumber(const std::string& text, unsigned long& value);
bool parseNumber(const std::string& text, double& value);

}  // namespace spancal::study
