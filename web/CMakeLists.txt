# The web page's folder, assembled beside the program (<program's folder>/web):
# the files of static/ and three.js from web/node_modules (npm ci, run by
# scripts/setup.sh), so that nothing is fetched from a CDN at run time.
set(PUPPETSEARCH_WEB_OUT "${CMAKE_BINARY_DIR}/src/cli/web")
set(three "${CMAKE_CURRENT_SOURCE_DIR}/node_modules/three/build/three.module.min.js")
file(GLOB static_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/static/*")
if(NOT EXISTS "${three}")
  message(WARNING "three.js is not installed in web/node_modules: run scripts/setup.sh "
                  "(npm ci in web/); the web page will not be built")
  return()
endif()
add_custom_command(
  OUTPUT "${PUPPETSEARCH_WEB_OUT}/three.module.js" "${PUPPETSEARCH_WEB_OUT}/.stamp"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${PUPPETSEARCH_WEB_OUT}"
  COMMAND "${CMAKE_COMMAND}" -E copy ${static_files} "${PUPPETSEARCH_WEB_OUT}/"
  COMMAND "${CMAKE_COMMAND}" -E copy "${three}" "${PUPPETSEARCH_WEB_OUT}/three.module.js"
  COMMAND "${CMAKE_COMMAND}" -E touch "${PUPPETSEARCH_WEB_OUT}/.stamp"
  DEPENDS ${static_files} "${three}"
  COMMENT "Assembling the web page's folder")
add_custom_target(puppetsearch_web ALL DEPENDS "${PUPPETSEARCH_WEB_OUT}/.stamp")
