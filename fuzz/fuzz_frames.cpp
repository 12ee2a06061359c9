// libFuzzer target: one input through run_frames (see fuzz_frames.hpp).
#include "fuzz_frames.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto problems = ps::fuzz::run_frames(data, size);
  for (const auto& p : problems) fmt::print(stderr, "fuzz contract violation: {}\n", p);
  if (!problems.empty()) std::abort();
  return 0;
}
