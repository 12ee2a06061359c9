// libFuzzer target: one input through run_take (see fuzz_take.hpp).
#include <cstdio>
#include <cstdlib>

#include "fuzz_take.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto problems = ps::fuzz::run_take({reinterpret_cast<const char*>(data), size});  // NOLINT: bytes as text
  for (const auto& p : problems) std::fprintf(stderr, "fuzz contract violation: %s\n", p.c_str());
  if (!problems.empty()) std::abort();
  return 0;
}
