# One interface target that carries the project's warning flags.
add_library(puppetsearch_warnings INTERFACE)
target_compile_options(puppetsearch_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Wunused -Woverloaded-virtual -Wconversion -Wno-sign-conversion
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # clang also counts INFINITY (a float) and assimp's float members widened into Eigen's
  # doubles, which are exact; the gcc builds (release) keep the check.
  target_compile_options(puppetsearch_warnings INTERFACE -Wno-double-promotion)
endif()

# puppetsearch_module(NAME DEPS...): a library from every .cpp in the calling folder.
function(puppetsearch_module name)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
  if(NOT sources)
    return()
  endif()
  add_library(ps_${name} STATIC ${sources})
  target_include_directories(ps_${name} PUBLIC "${PROJECT_SOURCE_DIR}/src")
  target_link_libraries(ps_${name} PUBLIC ${ARGN} PRIVATE puppetsearch_warnings)
endfunction()
