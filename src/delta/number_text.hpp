#pragma once
// How messages print numbers: one place, so that no message prints 154 digits of 1e300 or six
// decimals of a frequency. A value the user gave is echoed as the shortest text that reads back
// as it ("0.001", "1e+300"); a value the program computed (a frequency, a rate, a count of
// substeps) is a measurement, shown to four significant digits ("5.333e+152", "695.2").
#include <string>

namespace delta {

/// `x` to `precision` significant digits, the shorter of fixed and scientific ("0.2", "1e+15");
/// "nan", "inf" and "-inf" as such.
std::string format_number(double x, int precision = 10);

/// The shortest text that reads back as `x` (a value echoed from an input).
std::string shortest_text(double x);

/// A computed value as messages show it: four significant digits (%.4g).
std::string format_measurement(double x);

}  // namespace delta
