#include "delta/number_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace delta {

namespace {

std::string special(double x) {
  if (std::isnan(x)) return "nan";
  return x > 0 ? "inf" : "-inf";
}

}  // namespace

std::string format_number(double x, int precision) {
  if (!std::isfinite(x)) return special(x);
  char text[64];
  std::snprintf(text, sizeof text, "%.*g", precision < 1 ? 1 : precision > 17 ? 17 : precision, x);
  return text;
}

std::string shortest_text(double x) {
  if (!std::isfinite(x)) return special(x);
  char text[32];
  const std::to_chars_result end = std::to_chars(text, text + sizeof text, x);
  return {text, end.ptr};
}

std::string format_measurement(double x) { return format_number(x, 4); }

}  // namespace delta
