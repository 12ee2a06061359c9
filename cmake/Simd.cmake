# AVX2 and FMA when the build machine has them. The ranking kernels
# (src/retrieval) are written for 8-wide registers; with SSE2 alone they run, about
# half as fast. PUPPETSEARCH_SIMD: AUTO (use them if this machine runs them), ON
# (always, for a build meant for another AVX2 machine) or OFF (portable x86-64).
set(PUPPETSEARCH_SIMD AUTO CACHE STRING "AVX2 and FMA code: AUTO, ON or OFF")
set_property(CACHE PUPPETSEARCH_SIMD PROPERTY STRINGS AUTO ON OFF)

set(_simd_flags -mavx2 -mfma)
set(_simd_use OFF)
if(PUPPETSEARCH_SIMD STREQUAL "ON")
  set(_simd_use ON)
elseif(PUPPETSEARCH_SIMD STREQUAL "AUTO" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma")
  check_cxx_source_runs([[
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 0 : 1;
    }]] PUPPETSEARCH_HOST_HAS_AVX2_FMA)
  unset(CMAKE_REQUIRED_FLAGS)
  if(PUPPETSEARCH_HOST_HAS_AVX2_FMA)
    set(_simd_use ON)
  endif()
endif()
if(_simd_use)
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:${_simd_flags}>")
  message(STATUS "puppetsearch: AVX2 and FMA code")
else()
  message(STATUS "puppetsearch: portable x86-64 code (no AVX2)")
endif()
