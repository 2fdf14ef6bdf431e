#pragma once
// Strict command-line parsing shared by the board and emulator executables (no exceptions, no
// allocation: messages go into a caller's buffer). Integers are decimal integers (no "0x10",
// "2.9", " 5" or trailing text) within a stated range; numbers are finite decimal numbers (no
// nan, inf, hex) within a stated range; every error message names the option and its range.
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace wbc::apps {

inline constexpr int kNameCapacity = 16;  ///< IFNAMSIZ: 15 characters and the terminating zero

/// Outcome of parsing a whole command line.
enum class ArgsStatus : std::uint8_t {
  kOk = 0,
  kHelp = 1,   ///< --help / -h: print the usage to stdout, exit 0
  kError = 2,  ///< the message names the bad option; exit 2
};

/// A message buffer for parse errors (printf-style, truncating).
struct ArgsMessage {
  char text[512] = {};
  void set(const char* format, ...) __attribute__((format(printf, 2, 3))) {
    va_list ap;
    va_start(ap, format);
    std::vsnprintf(text, sizeof text, format, ap);
    va_end(ap);
  }
};

/// A decimal integer: optional sign, then digits only.
inline bool isDecimalInteger(const char* t) {
  if (t == nullptr) return false;
  if (*t == '+' || *t == '-') ++t;
  if (*t == '\0') return false;
  for (; *t != '\0'; ++t)
    if (*t < '0' || *t > '9') return false;
  return true;
}

/// A decimal number: sign, digits, fraction, exponent (the grammar of tools/urdf_loader.cpp).
inline bool isDecimalNumber(const char* t) {
  if (t == nullptr) return false;
  if (*t == '+' || *t == '-') ++t;
  int digits = 0;
  while (*t >= '0' && *t <= '9') ++t, ++digits;
  if (*t == '.') {
    ++t;
    while (*t >= '0' && *t <= '9') ++t, ++digits;
  }
  if (digits == 0) return false;
  if (*t == 'e' || *t == 'E') {
    ++t;
    if (*t == '+' || *t == '-') ++t;
    if (*t < '0' || *t > '9') return false;
    while (*t >= '0' && *t <= '9') ++t;
  }
  return *t == '\0';
}

/// `option` 'text' as an integer in [min, max] (unit: a word for the message, may be "").
inline bool parseInteger(const char* option, const char* text, long long min, long long max, const char* unit,
                         long long& out, ArgsMessage& msg) {
  const char* space = unit[0] != '\0' ? " " : "";
  if (!isDecimalInteger(text)) {
    msg.set("%s '%s': not an integer; must be an integer in [%lld, %lld]%s%s", option, text, min, max, space, unit);
    return false;
  }
  errno = 0;
  const long long v = std::strtoll(text, nullptr, 10);
  if (errno == ERANGE || v < min || v > max) {
    msg.set("%s '%s': out of range; must be an integer in [%lld, %lld]%s%s", option, text, min, max, space, unit);
    return false;
  }
  out = v;
  return true;
}

/// `option` 'text' as a finite number in [min, max].
inline bool parseNumber(const char* option, const char* text, double min, double max, const char* unit, double& out,
                        ArgsMessage& msg) {
  const char* space = unit[0] != '\0' ? " " : "";
  if (!isDecimalNumber(text)) {
    msg.set("%s '%s': not a finite decimal number; must be in [%.10g, %.10g]%s%s", option, text, min, max, space, unit);
    return false;
  }
  const double v = std::strtod(text, nullptr);
  if (!std::isfinite(v) || v < min || v > max) {
    msg.set("%s '%s': out of range; must be in [%.10g, %.10g]%s%s", option, text, min, max, space, unit);
    return false;
  }
  out = v;
  return true;
}

/// Splits "a,b,c" into names of at most kNameCapacity - 1 characters: the count, or -1 with a
/// message (an empty entry, a name too long, more than max entries).
inline int splitNames(const char* option, const char* text, char (*out)[kNameCapacity], int max, ArgsMessage& msg) {
  int n = 0;
  const char* p = text;
  for (;;) {
    const char* end = std::strchr(p, ',');
    const std::size_t len = end != nullptr ? static_cast<std::size_t>(end - p) : std::strlen(p);
    if (len == 0) {
      msg.set("%s '%s': empty name in the list", option, text);
      return -1;
    }
    if (len >= static_cast<std::size_t>(kNameCapacity)) {
      msg.set("%s '%s': name '%.*s' has %zu characters; an interface name has at most %d", option, text,
              static_cast<int>(len), p, len, kNameCapacity - 1);
      return -1;
    }
    if (n == max) {
      int total = n + 1;
      for (const char* q = end; q != nullptr; q = std::strchr(q + 1, ',')) ++total;
      msg.set("%s '%s': %d names; at most %d", option, text, total, max);
      return -1;
    }
    std::memcpy(out[n], p, len);
    out[n][len] = '\0';
    ++n;
    if (end == nullptr) return n;
    p = end + 1;
  }
}

/// Default interface names wbcvcan0..(max-1) capped at 4 (what scripts/vcan-run.sh creates), or
/// $WBC_VCAN_IFACES; the count, or -1 with a message for a bad $WBC_VCAN_IFACES.
inline int defaultInterfaces(char (*out)[kNameCapacity], int max, ArgsMessage& msg) {
  const char* env = std::getenv("WBC_VCAN_IFACES");
  if (env != nullptr && env[0] != '\0') return splitNames("WBC_VCAN_IFACES", env, out, max, msg);
  const int n = max < 4 ? max : 4;
  for (int i = 0; i < n; ++i) std::snprintf(out[i], kNameCapacity, "wbcvcan%d", i);
  return n;
}

/// For callers that only need the defaults (tests): a bad $WBC_VCAN_IFACES gives 0 names.
inline int defaultInterfaces(char (*out)[kNameCapacity], int max) {
  ArgsMessage ignored;
  const int n = defaultInterfaces(out, max, ignored);
  return n < 0 ? 0 : n;
}

/// Walks argv: flags (no value) and options with one value. Calls on(option, value) for each;
/// value is nullptr for a flag. Returns kHelp for --help/-h, kError (message set) for an unknown
/// option, a positional argument or a missing value, or what on() returned.
template <class IsFlag, class IsOption, class On>
ArgsStatus walkArgs(int argc, char** argv, IsFlag is_flag, IsOption is_option, On on, ArgsMessage& msg) {
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-h") == 0) return ArgsStatus::kHelp;
    if (is_flag(a)) {
      if (!on(a, nullptr)) return ArgsStatus::kError;
      continue;
    }
    if (!is_option(a)) {
      msg.set(a[0] == '-' ? "unknown option '%s'" : "unexpected argument '%s' (options start with --)", a);
      return ArgsStatus::kError;
    }
    if (i + 1 >= argc) {
      msg.set("option %s needs a value", a);
      return ArgsStatus::kError;
    }
    if (!on(a, argv[++i])) return ArgsStatus::kError;
  }
  return ArgsStatus::kOk;
}

}  // namespace wbc::apps
