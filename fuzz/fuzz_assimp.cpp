// libFuzzer target: one input through run_assimp (see fuzz_inputs.hpp): its first byte
// picks FBX, glTF, GLB or Collada, the rest goes to assimp and our scene reader.
#include "fuzz_inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ps::fuzz::abort_on(ps::fuzz::run_assimp(ps::fuzz::as_text(data, size)));
  return 0;
}
