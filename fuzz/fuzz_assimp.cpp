// libFuzzer target: one input through run_assimp (see fuzz_inputs.hpp): its first byte
// picks FBX, glTF, GLB or Collada, the rest goes to assimp and our scene reader.
#include "fuzz_inputs.hpp"

// Debian's assimp 5.2 leaks on some malformed Collada files (inside its loader, not
// ours), which LeakSanitizer would report as a crash of every such input: leaks are
// not checked here. Memory errors and crashes still are.
extern "C" const char* __asan_default_options() { return "detect_leaks=0"; }  // NOLINT

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ps::fuzz::abort_on(ps::fuzz::run_assimp(ps::fuzz::as_text(data, size)));
  return 0;
}
