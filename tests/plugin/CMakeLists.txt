# Warp plugins (<warpcheck/validate/warps/warp_plugin.h>): the example plugin in C, built here for
# tests/cli/test_cli_validate_adapters.cpp and, in the ctest fixture below, against the
# *installed* package with find_package(warpcheck) (tests/plugin/project), then validated with
# `warpcheck validate --plugin`; and broken plugins (C++) for the error paths.
enable_language(C)

add_library(warpcheck_example_plugin MODULE example_plugin.c)
target_link_libraries(warpcheck_example_plugin PRIVATE warpcheck::warp_plugin)
# No fused multiply-add: the same bits as depth_warp.py (see example_plugin.c).
target_compile_options(warpcheck_example_plugin PRIVATE -ffp-contract=off -Wall -Wextra)
set_target_properties(warpcheck_example_plugin PROPERTIES C_STANDARD 99 C_VISIBILITY_PRESET hidden)

foreach(variant bad_abi missing_warp)
  add_library(warpcheck_plugin_${variant} MODULE bad_plugins.cpp)
  string(TOUPPER ${variant} upper)
  target_compile_definitions(warpcheck_plugin_${variant} PRIVATE WARPCHECK_${upper})
  target_link_libraries(warpcheck_plugin_${variant} PRIVATE warpcheck::warp_plugin)
  set_target_properties(warpcheck_plugin_${variant} PROPERTIES CXX_VISIBILITY_PRESET hidden)
endforeach()

# A plugin breaking the ABI's rules on purpose (issue 25): --plugin-config picks how.
add_library(warpcheck_plugin_hostile MODULE hostile_plugin.cpp)
target_link_libraries(warpcheck_plugin_hostile PRIVATE warpcheck::warp_plugin)
set_target_properties(warpcheck_plugin_hostile PROPERTIES CXX_VISIBILITY_PRESET hidden)

# The installed package: stage, configure and build the example plugin out of tree, make a
# tiny dataset and validate the plugin on it (the depth-image warp of a static scene is exact
# up to float rounding: far below 1e-3 px).
set(stage ${CMAKE_CURRENT_BINARY_DIR}/stage)
set(work ${CMAKE_CURRENT_BINARY_DIR}/installed)
add_test(NAME plugin_install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${stage})
add_test(NAME plugin_configure
  COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/project -B ${work}/build
          -DCMAKE_PREFIX_PATH=${stage} -DCMAKE_BUILD_TYPE=Release
          "-DCMAKE_C_FLAGS=${CMAKE_CXX_FLAGS}" "-DCMAKE_SHARED_LINKER_FLAGS=${CMAKE_SHARED_LINKER_FLAGS}")
add_test(NAME plugin_build COMMAND ${CMAKE_COMMAND} --build ${work}/build)
add_test(NAME plugin_dataset
  COMMAND $<TARGET_FILE:warpcheck> dataset ${CMAKE_CURRENT_SOURCE_DIR}/tiny_scene.json
          ${CMAKE_CURRENT_SOURCE_DIR}/tiny_path.json --out ${work}/ds --refresh 3)
add_test(NAME plugin_validate
  COMMAND $<TARGET_FILE:warpcheck> validate ${work}/ds --plugin ${work}/build/libexample_plugin.so
          --out ${work}/validation --require-all --fail-above noc_mean_px=0.001
          --fail-below noc_density=1)
set_tests_properties(plugin_install PROPERTIES FIXTURES_SETUP plugin_staged)
set_tests_properties(plugin_configure PROPERTIES FIXTURES_REQUIRED plugin_staged
                     FIXTURES_SETUP plugin_configured)
set_tests_properties(plugin_build PROPERTIES FIXTURES_REQUIRED plugin_configured
                     FIXTURES_SETUP plugin_built)
set_tests_properties(plugin_dataset PROPERTIES FIXTURES_SETUP plugin_dataset)
set_tests_properties(plugin_validate PROPERTIES FIXTURES_REQUIRED "plugin_built;plugin_dataset"
                     PASS_REGULAR_EXPRESSION "plugin-example_plugin: 5 pairs: 5 ok, 0 missing, 0 failed, 0 timeout")
