warpcheck_test(test_cli_render warpcheck::raytrace test_cli_render.cpp)
warpcheck_test(test_cli_objects warpcheck::flow test_cli_objects.cpp)
warpcheck_test(test_progress warpcheck_cli test_progress.cpp)
warpcheck_test(test_cli_validate warpcheck::report test_cli_validate.cpp)
warpcheck_test(test_cli_hostile_inputs warpcheck::raytrace test_cli_hostile_inputs.cpp)
warpcheck_test(test_cli_outputs warpcheck::raytrace test_cli_outputs.cpp)
warpcheck_test(test_cli_images warpcheck::report test_cli_images.cpp)
warpcheck_test(test_cli_validate_adapters warpcheck::report test_cli_validate_adapters.cpp)
target_compile_definitions(test_cli_validate_adapters PRIVATE
  WARPCHECK_EXAMPLE_PLUGIN="$<TARGET_FILE:warpcheck_example_plugin>"
  WARPCHECK_BAD_ABI_PLUGIN="$<TARGET_FILE:warpcheck_plugin_bad_abi>"
  WARPCHECK_MISSING_WARP_PLUGIN="$<TARGET_FILE:warpcheck_plugin_missing_warp>")
add_dependencies(test_cli_validate_adapters warpcheck_example_plugin warpcheck_plugin_bad_abi
                 warpcheck_plugin_missing_warp)
warpcheck_test(test_cli_image_reader warpcheck::report test_cli_image_reader.cpp)
warpcheck_test(test_cli_dataset_copy warpcheck::report test_cli_dataset_copy.cpp)
warpcheck_test(test_cli_hostile_warps warpcheck::report test_cli_hostile_warps.cpp)
target_compile_definitions(test_cli_hostile_warps PRIVATE
  WARPCHECK_HOSTILE_PLUGIN="$<TARGET_FILE:warpcheck_plugin_hostile>"
  WARPCHECK_EXAMPLE_PLUGIN="$<TARGET_FILE:warpcheck_example_plugin>")
add_dependencies(test_cli_hostile_warps warpcheck_plugin_hostile warpcheck_example_plugin)
warpcheck_test(test_cli_moving_objects warpcheck::report test_cli_moving_objects.cpp)
