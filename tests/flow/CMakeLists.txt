warpcheck_test(test_motion warpcheck::flow test_motion.cpp)
warpcheck_test(test_camera_path warpcheck::flow test_camera_path.cpp)
warpcheck_test(test_flow_models warpcheck::flow test_flow_models.cpp)
warpcheck_test(test_ground_truth warpcheck::flow test_ground_truth.cpp)
warpcheck_test(test_ground_truth_objects warpcheck::flow test_ground_truth_objects.cpp)
warpcheck_test(test_splat warpcheck::flow test_splat.cpp)
warpcheck_test(test_flow_io warpcheck::flow test_flow_io.cpp)
warpcheck_test(test_dataset warpcheck::flow test_dataset.cpp)
warpcheck_test(test_vector_isa warpcheck::flow test_vector_isa.cpp)
# Not warpcheck_test(): a short TIMEOUT, so a hang in rtcOccluded16 (a coherent context on this
# scene, Embree 3.13.5) fails the test instead of stalling the suite for 600 s.
add_executable(test_occlusion_packets test_occlusion_packets.cpp)
target_link_libraries(test_occlusion_packets PRIVATE warpcheck::flow GTest::gtest_main
                                                     warpcheck_warnings)
target_compile_definitions(test_occlusion_packets PRIVATE
  WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_occlusion_packets DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
warpcheck_test(test_object_flow warpcheck::flow test_object_flow.cpp)
warpcheck_test(test_pair_truth warpcheck::flow test_pair_truth.cpp)
