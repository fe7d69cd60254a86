#pragma once

#include <cstddef>
#include <cstdint>

namespace delta {

/// The CRC-32 of `size` more bytes after a CRC of `crc` (0 to start): the same value as zlib's
/// crc32(crc, data, size) and Python's zlib.crc32. On x86-64 processors with carry-less
/// multiplication (PCLMULQDQ) the bulk is folded 64 bytes at a time, several times faster than
/// zlib's tables; the rest, and other processors, go through zlib.
std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size);

}  // namespace delta
