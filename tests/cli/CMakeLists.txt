warpcheck_test(test_cli_render warpcheck::raytrace test_cli_render.cpp)
warpcheck_test(test_progress warpcheck_cli test_progress.cpp)
warpcheck_test(test_cli_validate warpcheck::report test_cli_validate.cpp)
warpcheck_test(test_cli_hostile_inputs warpcheck::raytrace test_cli_hostile_inputs.cpp)
