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
