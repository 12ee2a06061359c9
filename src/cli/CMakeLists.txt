file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(puppetsearch ${sources})
target_include_directories(puppetsearch PRIVATE "${PROJECT_SOURCE_DIR}/src")
target_link_libraries(puppetsearch PRIVATE ps_eval ps_server ps_app ps_device ps_io ps_features CLI11::CLI11 nlohmann_json::nlohmann_json
                      puppetsearch_warnings)
target_compile_definitions(puppetsearch PRIVATE
  PUPPETSEARCH_DEFAULT_DATA_DIR="${PUPPETSEARCH_DATA_DIR}"
  PUPPETSEARCH_VERSION="${PROJECT_VERSION}")
