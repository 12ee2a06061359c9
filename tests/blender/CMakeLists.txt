# Headless Blender tests (run_blender.sh runs each script in `blender -b`; skipped, 77,
# only when Blender is not installed). Each writes into blender-tests/<name>/.
find_program(BASH_PROGRAM bash)
if(NOT BASH_PROGRAM OR NOT TARGET puppetsearch)
  return()
endif()
set(blender_runner "${CMAKE_CURRENT_SOURCE_DIR}/run_blender.sh")
set(blender_out "${CMAKE_BINARY_DIR}/blender-tests")

# Issue #15 with Blender-written FBX and Collada (CLI only, no Python module).
add_test(NAME blender_fbx_collada
         COMMAND "${BASH_PROGRAM}" "${blender_runner}" 120 "${CMAKE_CURRENT_SOURCE_DIR}/fbx_collada_test.py"
                 --cli "$<TARGET_FILE:puppetsearch>" --data "${PUPPETSEARCH_DATA_DIR}/cmu"
                 --out "${blender_out}/fbx_collada")
set_tests_properties(blender_fbx_collada PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 150 COST 10)

# The add-on (blender/puppetsearch_blender), installed from its zip into each test's own
# Blender user folder, with this build's Python module. Under the sanitizer build the
# module is ASan-instrumented and Blender is not: run_blender.sh preloads the runtime
# into Blender alone, and Blender's own leaks are not this project's. The module's target
# is defined after tests/ (python/ comes last), so these are added once the whole
# project is read.
function(puppetsearch_blender_addon_tests here runner out)
  if(NOT TARGET ps_python)
    return()
  endif()
  set(addon_env "PUPPETSEARCH_PYTHON_DIR=$<TARGET_FILE_DIR:ps_python>")
  if(PUPPETSEARCH_SANITIZE)
    list(APPEND addon_env "PUPPETSEARCH_BLENDER_PRELOAD=${PUPPETSEARCH_ASAN_RUNTIME}" "ASAN_OPTIONS=detect_leaks=0")
  endif()
  # action: search with an imported BVH's action; apply: onto a renamed, re-rested rig;
  # puppet: record from the emulated puppet on a pseudo-terminal.
  foreach(case action apply puppet)
    add_test(NAME blender_addon_${case}
             COMMAND "${BASH_PROGRAM}" "${runner}" 90 "${here}/addon_test.py"
                     --case ${case} --cli "$<TARGET_FILE:puppetsearch>" --data "${PUPPETSEARCH_DATA_DIR}/cmu"
                     --source "${PROJECT_SOURCE_DIR}" --out "${out}/addon_${case}")
    set_tests_properties(blender_addon_${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 COST 10
                         ENVIRONMENT "${addon_env};BLENDER_USER_SCRIPTS=${out}/addon_${case}/user/scripts;BLENDER_USER_CONFIG=${out}/addon_${case}/user/config")
  endforeach()
  # The panel in a real Blender window under Xvfb: blender-tests/panel/panel.png.
  add_test(NAME blender_addon_panel_screenshot
           COMMAND "${BASH_PROGRAM}" "${runner}" --window 90 "${here}/addon_test.py"
                   --case screenshot --cli "$<TARGET_FILE:puppetsearch>" --data "${PUPPETSEARCH_DATA_DIR}/cmu"
                   --source "${PROJECT_SOURCE_DIR}" --out "${out}/panel")
  set_tests_properties(blender_addon_panel_screenshot PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 COST 10
                       ENVIRONMENT "${addon_env};BLENDER_USER_SCRIPTS=${out}/panel/user/scripts;BLENDER_USER_CONFIG=${out}/panel/user/config")
endfunction()
cmake_language(EVAL CODE "
  cmake_language(DEFER DIRECTORY [[${PROJECT_SOURCE_DIR}]] CALL puppetsearch_blender_addon_tests
                 [[${CMAKE_CURRENT_SOURCE_DIR}]] [[${blender_runner}]] [[${blender_out}]])")
