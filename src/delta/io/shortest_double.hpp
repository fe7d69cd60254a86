#pragma once

#include <cstddef>

namespace delta {

/// The characters of the shortest decimal that reads back as `value`, the same bytes as
/// `std::to_chars(first, last, value)` (fixed or scientific, whichever is shorter, fixed on a
/// tie; among the shortest, the nearest to `value`, ties to an even last digit), written at `out`;
/// returns the end, at most kShortestDoubleMaxChars on. It may overwrite bytes past the end, up to
/// kShortestDoubleScratch from `out`: give it that much room.
/// The digits by Schubfach (R. Giulietti, "The Schubfach way to render doubles", 2020: three
/// 128-bit products), the characters by SSE2 (16 digits in one vector, its trailing zeros counted
/// by a compare and a mask): about 1.5 times as fast as libstdc++'s Ryū (bench/bench_log.cpp).
char* write_shortest(char* out, double value);

constexpr int kShortestDoubleMaxChars = 24;  // "-2.2250738585072014e-308"
constexpr int kShortestDoubleScratch = 32;

}  // namespace delta
