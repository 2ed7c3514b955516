warpcheck_test(test_strict_json warpcheck::raytrace io/test_strict_json.cpp)
warpcheck_test(test_exr_io warpcheck::raytrace io/test_exr_io.cpp)
warpcheck_test(test_input_file warpcheck::raytrace io/test_input_file.cpp)
warpcheck_test(test_staged_directory warpcheck::raytrace io/test_staged_directory.cpp)
warpcheck_test(test_scene warpcheck::raytrace scene/test_scene.cpp)
warpcheck_test(test_watertight warpcheck::raytrace scene/test_watertight.cpp)
warpcheck_test(test_mesh_loader warpcheck::raytrace scene/test_mesh_loader.cpp)
warpcheck_test(test_scene_objects warpcheck::raytrace scene/test_scene_objects.cpp)
warpcheck_test(test_camera warpcheck::raytrace render/test_camera.cpp)
warpcheck_test(test_render warpcheck::raytrace render/test_render.cpp)
warpcheck_test(test_shading warpcheck::raytrace render/test_shading.cpp)
find_program(WARPCHECK_PYTHON3 python3)
if(WARPCHECK_PYTHON3)
  add_test(NAME make_assets_reproduces_scenes_assets
    COMMAND ${CMAKE_COMMAND} -DPYTHON=${WARPCHECK_PYTHON3} -DSOURCE=${PROJECT_SOURCE_DIR}
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/make_assets_out
            -P ${CMAKE_CURRENT_SOURCE_DIR}/scene/check_assets.cmake)
endif()
