#pragma once
// A small command-line parser shared by the examples: `--name value` options, `--flag`
// switches and positional arguments; unknown options and missing values are errors.

#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace subslam::examples {

class Args {
 public:
  /// `options` take a value, `flags` do not. `--help` prints `usage` and exits 0.
  Args(int argc, char** argv, std::string usage, const std::set<std::string>& options,
       const std::set<std::string>& flags)
      : usage_(std::move(usage)) {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--help" || arg == "-h") {
        std::cout << usage_ << '\n';
        std::exit(0);
      }
      if (arg.rfind("--", 0) == 0) {
        if (flags.count(arg)) {
          flags_.insert(arg);
        } else if (options.count(arg)) {
          if (i + 1 >= argc) fail("option " + arg + " needs a value");
          values_[arg] = argv[++i];
        } else {
          fail("unknown option " + arg);
        }
      } else {
        positional_.push_back(arg);
      }
    }
  }

  bool flag(const std::string& name) const { return flags_.count(name) > 0; }

  std::optional<std::string> get(const std::string& name) const {
    const auto it = values_.find(name);
    if (it == values_.end()) return std::nullopt;
    return it->second;
  }

  std::string required(const std::string& name) const {
    if (auto v = get(name)) return *v;
    fail("missing required option " + name);
  }

  double number(const std::string& name, double fallback) const {
    const auto v = get(name);
    if (!v) return fallback;
    try {
      std::size_t used = 0;
      const double x = std::stod(*v, &used);
      if (used != v->size()) throw std::invalid_argument("trailing characters");
      return x;
    } catch (const std::exception&) {
      fail("option " + name + " needs a number, got '" + *v + "'");
    }
  }

  const std::vector<std::string>& positional() const { return positional_; }

  [[noreturn]] void fail(const std::string& message) const {
    std::cerr << "error: " << message << "\n\n" << usage_ << '\n';
    std::exit(2);
  }

 private:
  std::string usage_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
  std::vector<std::string> positional_;
};

}  // namespace subslam::examples
