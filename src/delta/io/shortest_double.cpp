#include "delta/io/shortest_double.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace delta {

#if defined(__SSE2__)  // every x86-64 processor; elsewhere to_chars does it all (below)

namespace {

// g for 10^-k, k = -324 .. 292, split as g = high 2^63 + low (scripts/make_pow10_table.py).
struct Power {
  std::uint64_t high, low;
};
constexpr Power kPowers[] = {
#include "delta/io/pow10_table.inc"
};
constexpr int kMinK = -324;
static_assert(sizeof kPowers / sizeof kPowers[0] == 292 - kMinK + 1);

constexpr std::uint64_t kHiddenBit = std::uint64_t{1} << 52;
constexpr int kMinQ = -1074;  // the exponent of the subnormals' unit
constexpr std::uint64_t kMask63 = (std::uint64_t{1} << 63) - 1;

// floor(log10 2^q), floor(log10 (3/4) 2^q), floor(log2 10^e) over the ranges used here (the
// generator of the table checks each formula there exactly).
int floor_log10_pow2(int q) { return static_cast<int>((q * 661971961083LL) >> 41); }
int floor_log10_three_quarters_pow2(int q) { return static_cast<int>((q * 661971961083LL - 274743187321LL) >> 41); }
int floor_log2_pow10(int e) { return static_cast<int>((e * 913124641741LL) >> 38); }

__extension__ using Uint128 = unsigned __int128;

// cp g 2^-127 rounded to odd (the paper's rop): the sticky last bit keeps "exactly on a
// boundary" apart from "just past it".
std::uint64_t round_to_odd(const Power& g, std::uint64_t cp) {
  const Uint128 x = static_cast<Uint128>(g.low) * cp;
  const Uint128 y = static_cast<Uint128>(g.high) * cp;
  const std::uint64_t x1 = static_cast<std::uint64_t>(x >> 64);
  const std::uint64_t y0 = static_cast<std::uint64_t>(y), y1 = static_cast<std::uint64_t>(y >> 64);
  const std::uint64_t z = (y0 >> 1) + x1;
  const std::uint64_t vbp = y1 + (z >> 63);
  return vbp | (((z & kMask63) + kMask63) >> 63);
}

struct Decimal {
  std::uint64_t significand;  // may end in zeros
  int exponent;               // value = significand 10^exponent
};

// The shortest decimal in the rounding interval of v = c 2^q (c in [2^52, 2^53): a normal double),
// the nearest to v among them, a tie to the even one.
Decimal schubfach(int q, std::uint64_t c) {
  const std::uint64_t odd = c & 1;  // an odd c excludes the interval's ends
  const std::uint64_t cb = c << 2, cbr = cb + 2;
  std::uint64_t cbl;
  int k;
  if (c != kHiddenBit || q == kMinQ) {  // the usual spacing
    cbl = cb - 2;
    k = floor_log10_pow2(q);
  } else {  // at a power of 2 the gap below is half the gap above
    cbl = cb - 1;
    k = floor_log10_three_quarters_pow2(q);
  }
  const int h = q + floor_log2_pow10(-k) + 2;  // 1 .. 4
  const Power& g = kPowers[k - kMinK];
  const std::uint64_t vb = round_to_odd(g, cb << h);  // 4 v 10^-k and the interval's ends
  const std::uint64_t vbl = round_to_odd(g, cbl << h);
  const std::uint64_t vbr = round_to_odd(g, cbr << h);
  // Which candidate wins depends on the value's last bits, which no branch predictor can guess
  // (a branch here cost a third of the time): every test is computed and the answer selected by
  // masks. Normal doubles have s >= 10^15, so the paper's test s >= 100 always holds.
  const std::uint64_t s = vb >> 2;
  const std::uint64_t sp10 = 10 * (s / 10);  // one digit fewer: u' = sp10 or w' = sp10 + 10
  const std::uint64_t upin = vbl + odd <= sp10 << 2;
  const std::uint64_t wpin = ((sp10 + 10) << 2) + odd <= vbr;
  const std::uint64_t t = s + 1;  // else u = s or w = t
  const std::uint64_t uin = vbl + odd <= s << 2;
  const std::uint64_t win = (t << 2) + odd <= vbr;
  const auto cmp = static_cast<std::int64_t>(vb - ((s + t) << 1));  // both in: the nearer, a tie to even
  const std::uint64_t nearer_t = static_cast<std::uint64_t>(cmp > 0) | (static_cast<std::uint64_t>(cmp == 0) & s);
  const std::uint64_t pick_t = ((uin ^ win) & win) | (~(uin ^ win) & nearer_t & 1);
  const std::uint64_t shorter = sp10 + 10 * (upin ^ 1), longer = s + pick_t;
  const std::uint64_t use_shorter = 0 - (upin ^ wpin);  // all ones or zero
  return {(shorter & use_shorter) | (longer & ~use_shorter), k};
}

constexpr auto kPow10 = [] {  // 10^0 .. 10^16
  std::array<std::uint64_t, 17> powers{1};
  for (std::size_t i = 1; i < powers.size(); ++i) powers[i] = 10 * powers[i - 1];
  return powers;
}();
constexpr std::uint64_t kTenTo16 = 10000000000000000ULL;

int digit_count(std::uint64_t f) {  // f in [1, 10^16]
  const int bits = 64 - std::countl_zero(f);
  const int n = (bits * 1233) >> 12;  // floor(bits log10 2), within one of the answer
  return n + (f >= kPow10[n]);
}

// The eight digits of two numbers below 10^4 (in 16-bit lanes 0-3 and 4-7, each repeated four
// times), one per 16-bit lane: x/1000, x/100, x/10, x by multiply-high with rounded-up reciprocals
// (exact below 10^4; tests check every x), then each minus ten times its left neighbour.
__m128i digit_lanes(__m128i fours) {
  const __m128i reciprocals = _mm_setr_epi16(8389, 5243, 13108, -32768, 8389, 5243, 13108, -32768);
  const __m128i shifts = _mm_setr_epi16(1 << 7, 1 << 11, 1 << 13, -32768, 1 << 7, 1 << 11, 1 << 13, -32768);
  const __m128i quotients = _mm_mulhi_epu16(_mm_mulhi_epu16(_mm_slli_epi16(fours, 2), reciprocals), shifts);
  return _mm_sub_epi16(quotients, _mm_slli_epi64(_mm_mullo_epi16(quotients, _mm_set1_epi16(10)), 16));
}

// The 16 digits of g < 10^16 (leading zeros included) as ASCII, the first in byte 0.
__m128i sixteen_digits(std::uint64_t g) {
  const std::uint64_t high = g / 100000000;
  const std::uint64_t low = g - high * 100000000;
  const __m128i eights = _mm_set_epi64x(static_cast<long long>(low), static_cast<long long>(high));
  // Each eight-digit half by 10^4 (multiply by ceil(2^45/10^4), shift by 45): 32-bit lanes
  // [high / 10^4, high % 10^4, low / 10^4, low % 10^4].
  const __m128i quotient = _mm_srli_epi64(_mm_mul_epu32(eights, _mm_set1_epi32(static_cast<int>(0xd1b71759))), 45);
  const __m128i remainder = _mm_sub_epi32(eights, _mm_mul_epu32(quotient, _mm_set1_epi32(10000)));
  const __m128i fours = _mm_or_si128(quotient, _mm_slli_epi64(remainder, 32));
  const __m128i packed = _mm_packs_epi32(fours, fours);        // 16-bit: [a, b, c, d, a, b, c, d]
  const __m128i pairs = _mm_unpacklo_epi16(packed, packed);    // [a, a, b, b, c, c, d, d]
  const __m128i first = _mm_unpacklo_epi32(pairs, pairs);      // [a, a, a, a, b, b, b, b]
  const __m128i second = _mm_unpackhi_epi32(pairs, pairs);     // [c, c, c, c, d, d, d, d]
  return _mm_add_epi8(_mm_packus_epi16(digit_lanes(first), digit_lanes(second)), _mm_set1_epi8('0'));
}

void store8(char* p, std::uint64_t bytes) { std::memcpy(p, &bytes, 8); }  // little-endian: first byte first

// The digit string of f 10^e without its trailing zeros: a 17th leading digit when there is
// one, then 16 digits in a vector (zeros after the last one).
struct DigitString {
  char top;       // the first of 17 digits, or nothing (seventeen = 0)
  int seventeen;  // 1 if the significand has 17 digits
  __m128i rest;   // the other digits, left-aligned
  int digits;     // n, without trailing zeros
  int exponent;   // the value is d1...dn 10^exponent
  void store(char* p) const {  // n digits at p[0 .. n); p[n .. 17) overwritten
    p[0] = top;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(p + seventeen), rest);
  }
};

// The value top 10^(e+16) + rest 10^e (top < 10, rest < 10^16): with top = 0, rest must have 16
// digits (scaled up if need be, e lowered to match), so that its vector is left-aligned and the
// trailing '0' bytes count the zeros to drop, with no division.
DigitString digit_string(bool seventeen, std::uint64_t top, std::uint64_t rest, int e) {
  DigitString string;
  string.seventeen = seventeen;  // top != 0, known sooner by a comparison
  string.top = static_cast<char>('0' + top);
  string.rest = sixteen_digits(rest);
  const auto zeros = static_cast<std::uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(string.rest, _mm_set1_epi8('0'))));
  string.digits = 16 + string.seventeen - std::countl_one(zeros);
  string.exponent = e + 16 + string.seventeen - string.digits;
  return string;
}

// The digit string in std::to_chars' shortest layout: fixed where it is no longer than scientific.
char* write_decimal(char* out, bool seventeen, std::uint64_t top, std::uint64_t rest, int e10) {
  const DigitString d = digit_string(seventeen, top, rest, e10);  // here, not passed in: in registers
  const int n = d.digits;
  const int e = d.exponent;
  // "0.001" and "1e-03", "10000" and "1e+04" are as long; longer digit strings move the bounds.
  const bool fixed = n == 1 ? (e >= -3 && e <= 4) : (e >= -(n + 3) && e <= 5);
  if (fixed) {
    const int point = n + e;  // digits before the decimal point, -3 .. n + 5
    if (e >= 0) {             // up to 5 zeros after the digits
      d.store(out);
      store8(out + n, 0x3030303030303030ULL);
      return out + point;
    }
    if (point > 0) {
      d.store(out + 1);
      // The integer digits one place to the left, the usual few byte by byte (a call to memmove
      // would cost more than they do).
      out[0] = out[1];
      if (point > 1) out[1] = out[2];
      if (point > 2) out[2] = out[3];
      if (point > 3) std::memmove(out + 3, out + 4, static_cast<std::size_t>(point - 3));
      out[point] = '.';
      return out + n + 1;
    }
    store8(out, 0x3030303030302E30ULL);  // "0.000000": up to 3 zeros after the point
    d.store(out + 2 - point);
    return out + 2 - point + n;
  }
  d.store(out + 1);
  out[0] = out[1];
  char* p = out + 1;
  if (n > 1) {
    out[1] = '.';
    p = out + n + 1;
  }
  const int exponent = e + n - 1;
  *p++ = 'e';
  *p++ = exponent < 0 ? '-' : '+';
  auto magnitude = static_cast<unsigned>(exponent < 0 ? -exponent : exponent);
  if (magnitude >= 100) {
    *p++ = static_cast<char>('0' + magnitude / 100);
    magnitude %= 100;
  }
  p[0] = static_cast<char>('0' + magnitude / 10);
  p[1] = static_cast<char>('0' + magnitude % 10);
  return p + 2;
}

}  // namespace

char* write_shortest(char* out, double value) {
  const auto bits = std::bit_cast<std::uint64_t>(value);
  const auto biased_exponent = static_cast<int>((bits >> 52) & 0x7ff);
  const int q = biased_exponent - 1075;  // value = ±c 2^q
  if (biased_exponent == 0 || biased_exponent == 0x7ff || q > 0) {
    // Zero, subnormal, infinite, NaN: rare. |value| >= 2^53: to_chars writes such integers' exact
    // digits, not the shortest ones padded with zeros.
    return std::to_chars(out, out + kShortestDoubleMaxChars, value).ptr;
  }
  if (bits >> 63) *out++ = '-';
  const std::uint64_t c = kHiddenBit | (bits & (kHiddenBit - 1));
  if (q < 0 && q > -53 && (c & ((std::uint64_t{1} << -q) - 1)) == 0) {
    const std::uint64_t f = c >> -q;  // an integer below 2^53: its own digits, at most 16
    const int scale = 16 - digit_count(f);
    return write_decimal(out, false, 0, f * kPow10[scale], -scale);
  }
  // Schubfach's significand has 16 or 17 digits (10^15 < 2^52 <= s < 10 2^53 < 10^17).
  const Decimal decimal = schubfach(q, c);
  const std::uint64_t f = decimal.significand, top = f / kTenTo16;
  const bool seventeen = f >= kTenTo16;
  return write_decimal(out, seventeen, top, seventeen ? f - top * kTenTo16 : f, decimal.exponent);
}

#else

char* write_shortest(char* out, double value) {
  return std::to_chars(out, out + kShortestDoubleMaxChars, value).ptr;
}

#endif

}  // namespace delta
