#pragma once
// Tiny command-line helpers shared by the board and emulator executables (no exceptions).
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace wbc::apps {

/// Splits "a,b,c" into at most max names of capacity cap each; returns the count (0 on error).
inline int splitList(const char* text, char (*out)[16], int max) {
  int n = 0;
  const char* p = text;
  while (*p != '\0' && n < max) {
    const char* end = std::strchr(p, ',');
    const std::size_t len = end != nullptr ? static_cast<std::size_t>(end - p) : std::strlen(p);
    if (len == 0 || len >= 16) return 0;
    std::memcpy(out[n], p, len);
    out[n][len] = '\0';
    ++n;
    if (end == nullptr) break;
    p = end + 1;
  }
  return n;
}

inline bool parseLong(const char* text, long& out) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0') return false;
  out = v;
  return true;
}

inline bool parseDouble(const char* text, double& out) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') return false;
  out = v;
  return true;
}

/// Default interface names wbcvcan0.. (what scripts/vcan-run.sh creates), or $WBC_VCAN_IFACES.
inline int defaultInterfaces(char (*out)[16], int max) {
  const char* env = std::getenv("WBC_VCAN_IFACES");
  if (env != nullptr && env[0] != '\0') return splitList(env, out, max);
  const int n = max < 4 ? max : 4;
  for (int i = 0; i < n; ++i) std::snprintf(out[i], 16, "wbcvcan%d", i);
  return n;
}

}  // namespace wbc::apps
