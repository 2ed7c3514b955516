warpcheck_test(test_cli_render warpcheck::raytrace test_cli_render.cpp)
warpcheck_test(test_progress warpcheck_cli test_progress.cpp)
warpcheck_test(test_cli_outputs warpcheck::raytrace test_cli_outputs.cpp)
