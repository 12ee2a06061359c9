find_package(GTest REQUIRED)
include(GoogleTest)

# Suites whose SetUpTestSuite imports or trains an index run whole, as one ctest test
# each ("<suite>.all"): ctest runs every discovered test in a process of its own, and
# each would pay the set-up again (the GP-LVM suite's import takes about 18 s under
# AddressSanitizer).
set(PUPPETSEARCH_WHOLE_SUITES GplvmQueryTest QueryTest SkeletonGroupsTest JointMappingTest BenchRunTest
    EvaluationTest)

# One test program per module folder: tests/<module>/*_test.cpp -> ps_<module>_tests.
function(puppetsearch_tests module)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp")
  if(NOT sources OR NOT TARGET ${ARGV1})
    return()
  endif()
  add_executable(ps_${module}_tests ${sources})
  target_include_directories(ps_${module}_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(ps_${module}_tests PRIVATE ${ARGN} GTest::gtest_main puppetsearch_warnings)
  target_compile_definitions(ps_${module}_tests PRIVATE
    PUPPETSEARCH_DATA_DIR="${PUPPETSEARCH_DATA_DIR}"
    PUPPETSEARCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(PUPPETSEARCH_SANITIZE)
    # One precompiled header per test program for what nearly every test includes:
    # it halves the sanitizer build's test compilation. (Not -O0 for the tests: their
    # unoptimised copies of Eigen's and the libraries' inline code would be the ones
    # linked, and the libraries under test would run several times slower.)
    target_link_libraries(ps_${module}_tests PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)  # header-only
    target_precompile_headers(ps_${module}_tests PRIVATE <gtest/gtest.h> <Eigen/Core> <nlohmann/json.hpp>
                              <filesystem> <string> <vector>)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      target_compile_options(ps_${module}_tests PRIVATE "SHELL:-Xclang -fno-pch-timestamp")
    endif()
  endif()
  if(TARGET puppetsearch)
    target_compile_definitions(ps_${module}_tests PRIVATE PUPPETSEARCH_CLI="$<TARGET_FILE:puppetsearch>")
    add_dependencies(ps_${module}_tests puppetsearch)
  endif()
  set(whole "")
  foreach(source IN LISTS sources)
    file(READ "${source}" text)
    foreach(suite IN LISTS PUPPETSEARCH_WHOLE_SUITES)
      if(text MATCHES "TEST_F\\(${suite},")
        list(APPEND whole ${suite})
      endif()
    endforeach()
  endforeach()
  if(NOT whole)
    gtest_discover_tests(ps_${module}_tests DISCOVERY_TIMEOUT 60)
    return()
  endif()
  list(REMOVE_DUPLICATES whole)
  list(JOIN whole ".*:" excluded)
  gtest_discover_tests(ps_${module}_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${excluded}.*")
  foreach(suite IN LISTS whole)
    add_test(NAME ${suite}.all COMMAND ps_${module}_tests --gtest_filter=${suite}.*)
    set_tests_properties(${suite}.all PROPERTIES COST 100)
  endforeach()
endfunction()

puppetsearch_tests(core ps_core)
puppetsearch_tests(project ps_core)
puppetsearch_tests(math ps_math)
puppetsearch_tests(skeleton ps_skeleton)
puppetsearch_tests(io ps_io)
puppetsearch_tests(features ps_features ps_io)
puppetsearch_tests(segment ps_segment ps_io)
puppetsearch_tests(retrieval ps_retrieval ps_io)
puppetsearch_tests(cli ps_io nlohmann_json::nlohmann_json)
puppetsearch_tests(index ps_app)
puppetsearch_tests(puppet ps_puppet ps_io)
puppetsearch_tests(app ps_app nlohmann_json::nlohmann_json)
puppetsearch_tests(eval ps_eval nlohmann_json::nlohmann_json)

# The firmware, run in simavr: needs the AVR toolchain (firmware/CMakeLists.txt) and
# libsimavr. Not a puppetsearch_tests module: it links the simulator and a bench file.
find_package(PkgConfig QUIET)
if(TARGET puppet_firmware AND PkgConfig_FOUND)
  pkg_check_modules(SIMAVR IMPORTED_TARGET simavr)
  if(SIMAVR_FOUND)
    file(GLOB firmware_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/firmware/*.cpp")
    add_executable(ps_firmware_tests ${firmware_sources})
    target_include_directories(ps_firmware_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}/src")
    target_include_directories(ps_firmware_tests SYSTEM PRIVATE ${SIMAVR_INCLUDE_DIRS})
    target_link_libraries(ps_firmware_tests PRIVATE ps_device PkgConfig::SIMAVR elf GTest::gtest_main puppetsearch_warnings)
    target_compile_definitions(ps_firmware_tests PRIVATE
      PUPPET_FIRMWARE_ELF="$<TARGET_PROPERTY:puppet_firmware,ELF_FILE>")
    add_dependencies(ps_firmware_tests puppet_firmware)
    gtest_discover_tests(ps_firmware_tests DISCOVERY_TIMEOUT 60)
  endif()
endif()

puppetsearch_tests(server ps_server ps_io nlohmann_json::nlohmann_json)
# The web page end to end in headless Chromium (web/e2e/page_test.mjs); skipped (77)
# only when Chromium or playwright-core is not installed (scripts/setup.sh installs both).
if(TARGET ps_server_tests)
  add_executable(ps_make_take server/make_take.cpp)
  target_link_libraries(ps_make_take PRIVATE ps_puppet ps_io puppetsearch_warnings)
  if(TARGET puppetsearch_web)
    add_dependencies(ps_make_take puppetsearch_web)
  endif()
  find_program(NODE_PROGRAM node)
  if(NODE_PROGRAM)
    add_test(NAME web_e2e COMMAND "${NODE_PROGRAM}" "${PROJECT_SOURCE_DIR}/web/e2e/page_test.mjs"
             --cli "$<TARGET_FILE:puppetsearch>" --make-take "$<TARGET_FILE:ps_make_take>"
             --data "${PUPPETSEARCH_DATA_DIR}" --out "${CMAKE_BINARY_DIR}/web-e2e")
    set_tests_properties(web_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 COST 60)
    # The page with the emulated puppet attached (serve --device): web/e2e/device_test.mjs.
    add_test(NAME web_device_e2e COMMAND "${NODE_PROGRAM}" "${PROJECT_SOURCE_DIR}/web/e2e/device_test.mjs"
             --cli "$<TARGET_FILE:puppetsearch>" --make-take "$<TARGET_FILE:ps_make_take>"
             --data "${PUPPETSEARCH_DATA_DIR}" --out "${CMAKE_BINARY_DIR}/web-device-e2e")
    set_tests_properties(web_device_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 COST 15)
    # The page's results, previews and replay (results_test), its virtual puppet and
    # keyframes (puppet_test), and a keyboard-only run with export and errors
    # (workflow_test): web/e2e/*.mjs over web/e2e/harness.mjs.
    foreach(page_test results puppet workflow)
      add_test(NAME web_${page_test}_e2e COMMAND "${NODE_PROGRAM}" "${PROJECT_SOURCE_DIR}/web/e2e/${page_test}_test.mjs"
               --cli "$<TARGET_FILE:puppetsearch>" --make-take "$<TARGET_FILE:ps_make_take>"
               --data "${PUPPETSEARCH_DATA_DIR}" --out "${CMAKE_BINARY_DIR}/web-${page_test}-e2e")
      # COST (seconds, roughly): ctest starts the longest tests first, so that on a
      # fresh clone (no timing history) they overlap the many short ones instead of
      # running one after another at the end.
      set_tests_properties(web_${page_test}_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 COST 90)
    endforeach()
  endif()
endif()
puppetsearch_tests(device ps_device ps_io nlohmann_json::nlohmann_json)

# The demo's steps (scripts/demo-steps.sh --quick: info, import of the staged data,
# stats, behaviors, a clip query, a query with the sample take, export, a small eval,
# serve) with this build's program; fails when any step fails.
find_program(BASH_PROGRAM bash)
if(BASH_PROGRAM AND TARGET puppetsearch)
  add_test(NAME demo_steps COMMAND "${BASH_PROGRAM}" "${PROJECT_SOURCE_DIR}/scripts/demo-steps.sh" --quick
           "$<TARGET_FILE:puppetsearch>" "${PUPPETSEARCH_DATA_DIR}" "${CMAKE_BINARY_DIR}/demo-steps")
  set_tests_properties(demo_steps PROPERTIES TIMEOUT 300 COST 60)
endif()
# The Blender add-on and Blender-written files: tests/blender/CMakeLists.txt.
add_subdirectory(blender)
