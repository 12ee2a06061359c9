# The puppetsearch Python module (pybind11), built when Python 3's headers and
# pybind11 are installed (scripts/setup.sh installs Debian's python3-dev and
# pybind11-dev). The system interpreter, which Debian's Blender embeds, is preferred
# to one that comes first on PATH (a pyenv build without numpy, say).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "Python module: skipped (needs Python 3 headers and pybind11: python3-dev, pybind11-dev)")
  return()
endif()

file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
pybind11_add_module(ps_python MODULE ${sources})
set_target_properties(ps_python PROPERTIES OUTPUT_NAME puppetsearch)
target_link_libraries(ps_python PRIVATE ps_app puppetsearch_warnings)
target_compile_definitions(ps_python PRIVATE PUPPETSEARCH_VERSION="${PROJECT_VERSION}")
# pybind11's own headers trip the project's stricter warnings.
target_compile_options(ps_python PRIVATE -Wno-shadow -Wno-conversion -Wno-old-style-cast -Wno-double-promotion)

# tests/python/test_*.py under pytest, against this build's module and program.
if(PUPPETSEARCH_TESTS AND TARGET puppetsearch)
  execute_process(COMMAND "${Python_EXECUTABLE}" -c "import pytest, numpy"
                  RESULT_VARIABLE python_test_deps OUTPUT_QUIET ERROR_QUIET)
  if(NOT python_test_deps EQUAL 0)
    message(STATUS "Python module tests: skipped (needs numpy and pytest: python3-numpy, python3-pytest)")
    return()
  endif()
  set(python_test_env
      "PUPPETSEARCH_PYTHON_DIR=$<TARGET_FILE_DIR:ps_python>"
      "PUPPETSEARCH_CLI=$<TARGET_FILE:puppetsearch>"
      "PUPPETSEARCH_DATA=${PUPPETSEARCH_DATA_DIR}"
      "PUPPETSEARCH_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(PUPPETSEARCH_SANITIZE)
    # The interpreter is not instrumented: the ASan runtime must be loaded before it,
    # and libstdc++ with it (ASan finds the real __cxa_throw at start-up, before the
    # module would load it); the interpreter's own allocations are not this
    # project's leaks. UBSan stays on.
    set(asan_runtime "${PUPPETSEARCH_ASAN_RUNTIME}")  # the top CMakeLists.txt
    execute_process(COMMAND "${CMAKE_CXX_COMPILER}" -print-file-name=libstdc++.so
                    OUTPUT_VARIABLE cxx_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND python_test_env "LD_PRELOAD=${asan_runtime}:${cxx_runtime}" "ASAN_OPTIONS=detect_leaks=0"
         "PUPPETSEARCH_SANITIZED=1")
  endif()
  add_test(NAME python_module
           COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${PROJECT_SOURCE_DIR}/tests/python")
  set_tests_properties(python_module PROPERTIES ENVIRONMENT "${python_test_env}" TIMEOUT 300 COST 30)
endif()
