// libFuzzer harness: the log writer's number formatting and checksum against the standard ones.
// Each 8 bytes of input are a double's bits: write_shortest must give exactly std::to_chars'
// characters, write nothing past its scratch room, and read back as the same double; the whole
// input's CRC-32 must be zlib's.
//   bash scripts/fuzz.sh 600 numbers
#include <zlib.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "delta/io/crc32.hpp"
#include "delta/io/shortest_double.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (delta::crc32_update(0, data, size) != static_cast<std::uint32_t>(crc32(0, data, static_cast<uInt>(size)))) std::abort();
  for (std::size_t at = 0; at + 8 <= size; at += 8) {
    std::uint64_t bits;
    std::memcpy(&bits, data + at, 8);
    const double value = std::bit_cast<double>(bits);
    char expected[64], actual[2 * delta::kShortestDoubleScratch];
    std::memset(actual, '#', sizeof actual);
    const char* expected_end = std::to_chars(expected, expected + sizeof expected, value).ptr;
    const char* actual_end = delta::write_shortest(actual, value);
    const auto length = static_cast<std::size_t>(actual_end - actual);
    if (length != static_cast<std::size_t>(expected_end - expected) || std::memcmp(actual, expected, length) != 0) std::abort();
    for (std::size_t i = delta::kShortestDoubleScratch; i < sizeof actual; ++i) {
      if (actual[i] != '#') std::abort();
    }
    if (std::isfinite(value)) {
      double back = 0;
      std::from_chars(actual, actual_end, back);
      if (std::bit_cast<std::uint64_t>(back) != bits) std::abort();
    }
  }
  return 0;
}
