// A 64-bit FNV-1a hash, used to tell whether a file changed (not for security).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace ps {

constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
constexpr std::uint64_t kFnvPrime = 1099511628211ull;

constexpr std::uint64_t fnv1a(std::string_view bytes, std::uint64_t hash = kFnvOffset) {
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= kFnvPrime;
  }
  return hash;
}

// The same recurrence over 8-byte words (native order), then the tail bytes: several
// times faster, for files of tens of megabytes checked on every open. Not equal to
// fnv1a of the same bytes.
std::uint64_t fnv1a_words(std::string_view bytes, std::uint64_t hash = kFnvOffset);

std::string hex64(std::uint64_t value);

}  // namespace ps
