#pragma once
// FNV-1a, 64 bits: a cheap hash, stable across platforms and runs, to tell configs and sweeps
// apart (not for security). hex() is 16 lowercase hex digits.
#include <cstdint>
#include <cstdio>
#include <optional>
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
  std::string hex() const { return hash_text(hash_); }

  /// 16 lower-case hex digits, as config_hash and sweep_hash are written.
  static std::string hash_text(std::uint64_t hash) {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
    return text;
  }
  /// The value of hash_text's 16 digits; nullopt for any other text.
  static std::optional<std::uint64_t> hash_value(std::string_view text) {
    if (text.size() != 16) return std::nullopt;
    std::uint64_t value = 0;
    for (char c : text) {
      const int digit = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
      if (digit < 0) return std::nullopt;
      value = value << 4 | static_cast<std::uint64_t>(digit);
    }
    return value;
  }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace delta
