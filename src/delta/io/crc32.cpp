#include "delta/io/crc32.hpp"

#include <zlib.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define DELTA_CRC32_FOLDING 1
#include <immintrin.h>
#endif

namespace delta {

namespace {

#ifdef DELTA_CRC32_FOLDING

#define DELTA_FOLDING_TARGET __attribute__((target("pclmul,sse4.1")))

DELTA_FOLDING_TARGET inline __m128i load(const unsigned char* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

// x·k_low ⊕ x·k_high across the 64-bit halves: x carried forward by the distance k stands for.
DELTA_FOLDING_TARGET inline __m128i advance(__m128i x, __m128i k) {
  return _mm_xor_si128(_mm_clmulepi64_si128(x, k, 0x00), _mm_clmulepi64_si128(x, k, 0x11));
}

// Folding by carry-less multiplication (Gopal et al., "Fast CRC computation for generic polynomials
// using PCLMULQDQ", Intel 2009) in the bit-reflected domain of zlib's polynomial 0xEDB88320: the
// constants are x^n mod P(x) for the folding distances (512 ± 32 bits, 128 ± 32 bits, 64 bits) and
// the Barrett pair (P(x), floor(x^64 / P(x))), as given in that paper. `size` is a multiple of 16,
// at least 64; `crc` is the register, not the finished CRC (no inversions here).
DELTA_FOLDING_TARGET std::uint32_t fold(const unsigned char* data, std::size_t size, std::uint32_t crc) {
  const __m128i fold_by_4 = _mm_set_epi64x(0x1c6e41596, 0x154442bd4);
  const __m128i fold_by_1 = _mm_set_epi64x(0x0ccaa009e, 0x1751997d0);
  const __m128i fold_64 = _mm_set_epi64x(0, 0x163cd6124);
  const __m128i barrett = _mm_set_epi64x(0x1f7011641, 0x1db710641);
  const __m128i low_32 = _mm_setr_epi32(~0, 0, ~0, 0);

  __m128i x[4] = {_mm_xor_si128(load(data), _mm_cvtsi32_si128(static_cast<int>(crc))), load(data + 16),
                  load(data + 32), load(data + 48)};
  data += 64;
  size -= 64;
  for (; size >= 64; data += 64, size -= 64) {  // four independent lanes, 64 bytes a turn
    for (int lane = 0; lane < 4; ++lane) x[lane] = _mm_xor_si128(advance(x[lane], fold_by_4), load(data + 16 * lane));
  }
  __m128i r = x[0];  // the four lanes into one
  for (int lane = 1; lane < 4; ++lane) r = _mm_xor_si128(advance(r, fold_by_1), x[lane]);
  for (; size >= 16; data += 16, size -= 16) r = _mm_xor_si128(advance(r, fold_by_1), load(data));

  // 128 bits to 64, then Barrett reduction to the 32-bit remainder.
  r = _mm_xor_si128(_mm_srli_si128(r, 8), _mm_clmulepi64_si128(r, fold_by_1, 0x10));
  r = _mm_xor_si128(_mm_srli_si128(r, 4), _mm_clmulepi64_si128(_mm_and_si128(r, low_32), fold_64, 0x00));
  __m128i t = _mm_clmulepi64_si128(_mm_and_si128(r, low_32), barrett, 0x10);
  t = _mm_clmulepi64_si128(_mm_and_si128(t, low_32), barrett, 0x00);
  return static_cast<std::uint32_t>(_mm_extract_epi32(_mm_xor_si128(r, t), 1));
}

bool folding_available() {
  static const bool available = __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse4.1");
  return available;
}

#endif

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size) {
  auto bytes = static_cast<const unsigned char*>(data);
#ifdef DELTA_CRC32_FOLDING
  if (size >= 64 && folding_available()) {
    const std::size_t bulk = size & ~static_cast<std::size_t>(15);
    crc = ~fold(bytes, bulk, ~crc);
    bytes += bulk;
    size -= bulk;
  }
#endif
  // zlib takes at most 4 GiB at a time (uInt).
  while (size > 0) {
    const auto chunk = static_cast<uInt>(size > 0x40000000 ? 0x40000000 : size);
    crc = static_cast<std::uint32_t>(::crc32(crc, bytes, chunk));
    bytes += chunk;
    size -= chunk;
  }
  return crc;
}

}  // namespace delta
