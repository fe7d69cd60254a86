// write_shortest against std::to_chars, byte for byte: random bit patterns over the whole range,
// the values a log holds, and the edges (powers of ten and two and their neighbours, integers,
// the irregular spacing at powers of two, subnormals, zeros, infinities, NaN). The CRC-32 against
// zlib's over every length and alignment the folding path and its tail can meet.
#include "delta/io/shortest_double.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "delta/io/crc32.hpp"
#include "delta/number_text.hpp"

namespace delta {
namespace {

// The failing value in hexadecimal (exact) with both texts, or nothing.
std::string mismatch(double value) {
  char expected[64], actual[64];
  const char* expected_end = std::to_chars(expected, expected + sizeof expected, value).ptr;
  const char* actual_end = write_shortest(actual, value);
  const std::string want(expected, static_cast<std::size_t>(expected_end - expected));
  const std::string got(actual, static_cast<std::size_t>(actual_end - actual));
  if (want == got) return {};
  char hex[64];
  std::snprintf(hex, sizeof hex, "%a", value);
  return std::string(hex) + ": to_chars \"" + want + "\", write_shortest \"" + got + "\"";
}

int count_mismatches(const std::vector<double>& values) {
  int failures = 0;
  for (const double value : values) {
    const std::string problem = mismatch(value);
    if (problem.empty()) continue;
    if (++failures <= 5) ADD_FAILURE() << problem;
  }
  return failures;
}

TEST(ShortestDouble, IsToCharsOnRandomBitPatterns) {
  std::mt19937_64 random(20261216);  // fixed seed
  std::vector<double> values;
  while (values.size() < 400000) {
    const double value = std::bit_cast<double>(random());
    if (std::isfinite(value)) values.push_back(value);
  }
  EXPECT_EQ(count_mismatches(values), 0);
}

TEST(ShortestDouble, IsToCharsOnTheValuesALogHolds) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> angle(-3.2, 3.2), small(-1e-3, 1e-3), large(-500.0, 500.0);
  std::vector<double> values;
  for (int i = 0; i < 100000; ++i) {
    values.push_back(angle(random));
    values.push_back(small(random));
    values.push_back(large(random));
    values.push_back(i * 0.001);  // t at 1 kHz: few digits, many trailing zeros
    values.push_back(i * 1e-4);
    values.push_back(static_cast<double>(i));
  }
  EXPECT_EQ(count_mismatches(values), 0);
}

TEST(ShortestDouble, IsToCharsAtTheEdges) {
  std::vector<double> values{0.0, -0.0, std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::quiet_NaN(), 9007199254740992.0, 9007199254740993.0,
                             4503599627370496.5, 1e22, 1e23, 5e-324, 2.2250738585072014e-308};
  for (int e = -330; e <= 310; ++e) {  // d 10^e and the neighbours of 10^e: every layout and exponent width
    for (int d = 1; d < 100; ++d) values.push_back(std::strtod((std::to_string(d) + "e" + std::to_string(e)).c_str(), nullptr));
    const double power = std::strtod(("1e" + std::to_string(e)).c_str(), nullptr);
    values.push_back(std::nextafter(power, 0.0));
    values.push_back(std::nextafter(power, 2.0 * power + 1.0));
  }
  for (int e = -1074; e <= 1023; ++e) {  // powers of two: the irregular spacing below them
    const double power = std::ldexp(1.0, e);
    for (const double value : {power, std::nextafter(power, 0.0), std::nextafter(power, 4.0 * power), 3.0 * power}) {
      values.push_back(value);
      values.push_back(-value);
    }
  }
  for (int x = 0; x < 10000; ++x) {  // every 4-digit group the digit conversion splits numbers into
    values.push_back(x);
    values.push_back(x * 1e12 + 1234.0);
    values.push_back(1.2345678e15 + x);
  }
  EXPECT_EQ(count_mismatches(values), 0);
}

TEST(ShortestDouble, WritesNothingBeyondItsScratchRoom) {
  for (const double value : {-1.2345678901234567e-100, 0.1, 123456.0, -0.0012345678901234567, 12345678901234567.0}) {
    char buffer[2 * kShortestDoubleScratch];
    std::memset(buffer, '#', sizeof buffer);
    const char* end = write_shortest(buffer, value);
    EXPECT_LE(end - buffer, kShortestDoubleMaxChars) << value;
    for (std::size_t i = kShortestDoubleScratch; i < sizeof buffer; ++i) EXPECT_EQ(buffer[i], '#') << value;
  }
}

TEST(Crc32, IsZlibsOverEveryLengthAndAlignment) {
  std::mt19937_64 random(3);
  std::vector<unsigned char> bytes(5000);
  for (auto& byte : bytes) byte = static_cast<unsigned char>(random());
  int failures = 0;
  for (std::size_t size = 0; size <= 1100; ++size) {
    for (const std::size_t offset : {0, 1, 13}) {
      const auto expected = static_cast<std::uint32_t>(crc32(0, bytes.data() + offset, static_cast<uInt>(size)));
      const std::uint32_t actual = crc32_update(0, bytes.data() + offset, size);
      // And continued from a CRC so far, as a writer does buffer by buffer.
      const auto expected_more = static_cast<std::uint32_t>(crc32(expected, bytes.data() + 2000, static_cast<uInt>(size)));
      const std::uint32_t actual_more = crc32_update(actual, bytes.data() + 2000, size);
      if ((actual != expected || actual_more != expected_more) && ++failures <= 5) {
        ADD_FAILURE() << "size " << size << ", offset " << offset << ": " << std::hex << actual << " vs zlib " << expected;
      }
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(crc32_update(0, "123456789", 9), 0xCBF43926u);  // the standard check value
}

TEST(NumberText, MessagesEchoInputsExactlyAndMeasurementsToFourDigits) {
  // A value the user gave reads back as itself, in the fewest characters.
  EXPECT_EQ(shortest_text(0.1), "0.1");
  EXPECT_EQ(shortest_text(1e300), "1e+300");
  EXPECT_EQ(shortest_text(-0.03), "-0.03");
  EXPECT_EQ(shortest_text(1e6), "1e+06");
  EXPECT_EQ(std::stod(shortest_text(0.18695262778297334)), 0.18695262778297334);
  // A computed value: four significant digits, never a 154-digit fixed-point number.
  EXPECT_EQ(format_measurement(695.2470237215317), "695.2");
  EXPECT_EQ(format_measurement(5.3329e150), "5.333e+150");
  EXPECT_EQ(format_measurement(6243836), "6.244e+06");
  EXPECT_EQ(format_measurement(0.000992), "0.000992");
  for (const double x : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(format_measurement(x), std::isnan(x) ? "nan" : "inf");
    EXPECT_EQ(shortest_text(-x), std::isnan(x) ? "nan" : "-inf");
  }
  EXPECT_EQ(format_number(1.0 / 3.0), "0.3333333333");
}

}  // namespace
}  // namespace delta
