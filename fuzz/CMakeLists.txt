# libFuzzer targets fuzz_bvh, fuzz_asf, fuzz_amc, fuzz_assimp, fuzz_frames, fuzz_take, fuzz_descriptions
# which also compiles every library with -fsanitize=fuzzer-no-link,address,undefined;
# run them with scripts/fuzz.sh).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PUPPETSEARCH_FUZZ needs clang++ (libFuzzer); use `cmake --preset fuzz`")
endif()

# The static ASan runtime, which libFuzzer needs first in line: the dev preset links
# every other program with the shared one (the top CMakeLists.txt).
set(fuzz_runtime -static-libsan)

# assimp: FBX, glTF and Collada through src/io/assimp_*.cpp.
foreach(target bvh asf amc assimp)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_include_directories(fuzz_${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined ${fuzz_runtime})
  target_link_libraries(fuzz_${target} PRIVATE ps_io puppetsearch_warnings)
endforeach()

# The wire decoder (src/device): fuzz_frames.
add_executable(fuzz_frames fuzz_frames.cpp)
target_include_directories(fuzz_frames PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_options(fuzz_frames PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_frames PRIVATE -fsanitize=fuzzer,address,undefined ${fuzz_runtime})
target_link_libraries(fuzz_frames PRIVATE ps_device puppetsearch_warnings)

# The index's row decoding (src/index/index_rows.hpp): fuzz_index_rows.
add_executable(fuzz_index_rows fuzz_index_rows.cpp)
target_compile_options(fuzz_index_rows PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_index_rows PRIVATE -fsanitize=fuzzer,address,undefined ${fuzz_runtime})
target_link_libraries(fuzz_index_rows PRIVATE ps_index puppetsearch_warnings)

# The web API's request bodies (src/server/body.hpp): fuzz_json_bodies.
add_executable(fuzz_json_bodies fuzz_json_bodies.cpp)
target_compile_options(fuzz_json_bodies PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_json_bodies PRIVATE -fsanitize=fuzzer,address,undefined ${fuzz_runtime})
target_link_libraries(fuzz_json_bodies PRIVATE ps_server puppetsearch_warnings)

# Text that comes in beside the motion files: take files (src/puppet) and import's
# description files (src/app): fuzz_take, fuzz_descriptions.
foreach(pair take:ps_puppet descriptions:ps_app)
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 target)
  list(GET pair 1 library)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_include_directories(fuzz_${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined ${fuzz_runtime})
  target_link_libraries(fuzz_${target} PRIVATE ${library} puppetsearch_warnings)
endforeach()
