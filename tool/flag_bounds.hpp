// Bounds of the numeric flags (issue 18 "Bounded resources"): every numeric flag of run, batch and
// verify accepts a documented range (docs/cli.md), and a value outside it, or one that is not a
// number, is refused with the reason (exit 2). The check is a CLI11 validator, so the --params file
// goes through it too (applyParamsText runs the option's callback).
#pragma once

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace mrac::tool {

/// A number as the messages print it: 6 significant digits.
inline std::string boundText(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

/// Parses a whole string as a finite double: false (and `why`) for text, trailing characters, NaN, or a
/// number beyond the range of a double (a 309-digit integer, 1e999).
inline bool parseFlagNumber(const std::string& text, double& x, std::string& why) {
  std::string shown =
      text.size() > 40 ? text.substr(0, 20) + "...(" + std::to_string(text.size()) + " characters)" : text;
  const size_t a = text.find_first_not_of(" \t");
  if (a == std::string::npos) {
    why = "expected a number, got an empty value";
    return false;
  }
  const char* begin = text.c_str() + a;
  char* end = nullptr;
  errno = 0;
  x = std::strtod(begin, &end);
  if (end == begin) {
    why = "expected a number, got '" + shown + "'";
    return false;
  }
  while (*end == ' ' || *end == '\t') ++end;
  if (*end != '\0') {
    why = "expected a number, got '" + shown + "'";
    return false;
  }
  if (std::isnan(x)) {
    why = "expected a number, got NaN";
    return false;
  }
  if (errno == ERANGE && std::isinf(x)) {
    why = "'" + shown + "' is beyond the range of a number (about 1.8e308)";
    return false;
  }
  if (std::isinf(x)) {
    why = "expected a finite number, got '" + shown + "'";
    return false;
  }
  return true;
}

/// A validator accepting numbers in [lo, hi] (and exactly 0 when `zero_means` is not empty: "0 = from
/// the file"); `integer`: whole numbers only. The message of a refused value says why: `low_why` below
/// lo, `high_why` above hi, and the accepted range. An integer flag takes it with ->transform (not
/// ->check, which makes a validator non-modifying): "1e3" is passed on as "1000".
inline CLI::Validator bounded(double lo, double hi, const std::string& unit, const std::string& low_why,
                              const std::string& high_why, bool integer = false, const std::string& zero_means = "") {
  const std::string u = unit.empty() ? "" : " " + unit;
  const std::string range =
      (zero_means.empty() ? "" : "0 (" + zero_means + ") or ") + boundText(lo) + " to " + boundText(hi) + u;
  CLI::Validator v(
      [=](std::string& in) -> std::string {
        double x = 0;
        std::string why;
        if (!parseFlagNumber(in, x, why)) return why + " (accepted: " + range + ")";
        if (integer && x != std::floor(x)) return "expected a whole number, got " + in + " (accepted: " + range + ")";
        if (x == 0 && !zero_means.empty()) return std::string();
        if (x < lo)
          return boundText(x) + u + " is below " + boundText(lo) + u + ": " + low_why + " (accepted: " + range + ")";
        if (x > hi)
          return boundText(x) + u + " is above " + boundText(hi) + u + ": " + high_why + " (accepted: " + range + ")";
        if (integer) in = std::to_string(static_cast<long long>(x));  // "1e3" → "1000" (with ->transform)
        return std::string();
      },
      "[" + range + "]");
  return v;
}

/// mrac report --snapshots: at most this many times (a list, or a window's N). Each snapshot is a panel
/// at least 90 px wide in one strip per view (formats/robot_snapshots.cpp): 200 make an 18,000 px strip,
/// which the page already shrinks to a few pixels a figure.
constexpr int kMaxSnapshots = 200;
constexpr const char* kMaxSnapshotsWhy =
    "each snapshot is a panel at least 90 px wide in one strip, and 200 already make an 18,000 px strip that the page "
    "shrinks to a few pixels a figure";

/// A bound of a derived workload (the simulation steps of a replay, ...) that refuses what the flags
/// make: a usage error (exit 2) like a refused flag value.
class BoundRefused : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace mrac::tool
