#pragma once
// FNV-1a, 64 bits: a cheap hash, stable across platforms and runs, to tell configs and sweeps
// apart (not for security). hex() is 16 lowercase hex digits.
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace delta {

class Fnv1a {
 public:
  Fnv1a& add(std::string_view bytes) {
    for (unsigned char c : bytes) hash_ = (hash_ ^ c) * 0x100000001b3ULL;
    return *this;
  }
  std::uint64_t value() const { return hash_; }
  std::string hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash_));
    return text;
  }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace delta
