#include "core/hash.hpp"

#include <cstring>

#include <fmt/format.h>

namespace ps {

std::string hex64(std::uint64_t value) { return fmt::format("{:016x}", value); }

std::uint64_t fnv1a_words(std::string_view bytes, std::uint64_t hash) {
  std::size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t word;
    std::memcpy(&word, bytes.data() + i, 8);
    hash = (hash ^ word) * kFnvPrime;
  }
  for (; i < bytes.size(); ++i) hash = (hash ^ static_cast<unsigned char>(bytes[i])) * kFnvPrime;
  return hash;
}

}  // namespace ps
