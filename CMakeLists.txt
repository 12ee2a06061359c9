cmake_minimum_required(VERSION 3.25)
project(puppetsearch VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g -DNDEBUG")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # Paths relative to the checkout, so that clones in other folders share the cache.
  # The sloppiness lets ccache cache what the tests' precompiled headers build (ccache's
  # manual, "Precompiled headers"; clang also needs -fno-pch-timestamp, below).
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CMAKE_COMMAND};-E;env;CCACHE_BASEDIR=${CMAKE_SOURCE_DIR};CCACHE_NOHASHDIR=1;CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime;${CCACHE_PROGRAM}")
endif()

option(PUPPETSEARCH_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(PUPPETSEARCH_TESTS "Build the tests" ON)
option(PUPPETSEARCH_BENCH "Build the benchmarks" ON)
option(PUPPETSEARCH_FUZZ "Build the libFuzzer targets (clang only)" OFF)
set(PUPPETSEARCH_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/mocap" CACHE PATH
    "Folder with the real CMU motion capture data used by tests and benchmarks")

# The Python module (python/) links the project's static libraries into a shared
# object, so they are built position-independent.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(cmake/Warnings.cmake)
include(cmake/Simd.cmake)
if(PUPPETSEARCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # One ASan runtime, shared, in programs and in the Python module alike: the module's
    # tests preload it into the interpreter, and the programs they start inherit that
    # (clang's default, a static runtime in each program, refuses to run beside it).
    execute_process(COMMAND "${CMAKE_CXX_COMPILER}" -print-file-name=libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so
                    OUTPUT_VARIABLE PUPPETSEARCH_ASAN_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
    get_filename_component(asan_runtime_dir "${PUPPETSEARCH_ASAN_RUNTIME}" DIRECTORY)
    add_link_options(-shared-libasan "LINKER:-rpath,${asan_runtime_dir}")
  else()
    execute_process(COMMAND "${CMAKE_CXX_COMPILER}" -print-file-name=libasan.so
                    OUTPUT_VARIABLE PUPPETSEARCH_ASAN_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
  endif()
endif()
if(PUPPETSEARCH_FUZZ AND PUPPETSEARCH_SANITIZE)
  # Edge counters for libFuzzer's guidance in every library, so that one sanitizer
  # build serves the tests and the fuzz targets (preset dev). Counters only, no
  # comparison tracing: that would put a call on every comparison the tests make.
  add_compile_options(-fsanitize-coverage=inline-8bit-counters,pc-table)
endif()
if(PUPPETSEARCH_SANITIZE OR PUPPETSEARCH_FUZZ)
  # The ranking's lane kernels for the default d = 5 only (retrieval/subspace_lanes.hpp):
  # under the sanitizers each further size costs minutes of compilation.
  add_compile_definitions(PUPPETSEARCH_LANES_DEFAULT_DIMS_ONLY)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# FBX, glTF 2.0 and Collada (src/io/assimp_*.cpp). Not optional: scripts/setup.sh
# installs Debian's libassimp-dev.
find_package(assimp QUIET)
if(NOT TARGET assimp::assimp)
  message(FATAL_ERROR "assimp (libassimp-dev) not found: it reads and writes FBX, glTF and "
                      "Collada; run scripts/setup.sh or install libassimp-dev")
endif()

# The candidate stage's nearest-neighbour graph (src/retrieval/candidates.cpp):
# header-only, Debian's libhnswlib-dev.
find_path(HNSWLIB_INCLUDE_DIR hnswlib/hnswlib.h)
if(NOT HNSWLIB_INCLUDE_DIR)
  message(FATAL_ERROR "hnswlib (libhnswlib-dev) not found: the candidate stage for large indexes "
                      "uses it; run scripts/setup.sh or install libhnswlib-dev")
endif()

add_subdirectory(src/core)
add_subdirectory(src/math)
add_subdirectory(src/skeleton)
add_subdirectory(src/io)
add_subdirectory(src/features)
add_subdirectory(src/puppet)
add_subdirectory(src/segment)
add_subdirectory(src/retrieval)
add_subdirectory(src/index)
add_subdirectory(src/device)
add_subdirectory(src/app)
add_subdirectory(src/eval)
add_subdirectory(src/server)
add_subdirectory(web)
add_subdirectory(src/cli)
add_subdirectory(firmware)

if(PUPPETSEARCH_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The Python module, when Python 3's headers and pybind11 are found, and its tests
# (python/CMakeLists.txt; after enable_testing).
add_subdirectory(python)
if(PUPPETSEARCH_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(microbench)
  endif()
endif()
if(PUPPETSEARCH_FUZZ)
  add_subdirectory(fuzz)
endif()
