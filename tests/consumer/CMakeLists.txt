# Installs warpcheck into a staging prefix and builds a tiny find_package(warpcheck) consumer
# against it, then runs it: proves the installed package config works.
set(stage ${CMAKE_CURRENT_BINARY_DIR}/stage)
add_test(NAME consumer_install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${stage})
add_test(NAME consumer_configure
  COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/project -B ${CMAKE_CURRENT_BINARY_DIR}/build
          -DCMAKE_PREFIX_PATH=${stage} -DCMAKE_BUILD_TYPE=Release
          # Same compiler flags as this build: an ASan build's libraries need the ASan runtime.
          "-DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}")
add_test(NAME consumer_build COMMAND ${CMAKE_COMMAND} --build ${CMAKE_CURRENT_BINARY_DIR}/build)
add_test(NAME consumer_run
  COMMAND ${CMAKE_CURRENT_BINARY_DIR}/build/consumer ${PROJECT_SOURCE_DIR}/scenes/hills.json
          ${CMAKE_CURRENT_BINARY_DIR}/consumer.exr)
set_tests_properties(consumer_install PROPERTIES FIXTURES_SETUP consumer_staged)
set_tests_properties(consumer_configure PROPERTIES FIXTURES_REQUIRED consumer_staged
                     FIXTURES_SETUP consumer_configured)
set_tests_properties(consumer_build PROPERTIES FIXTURES_REQUIRED consumer_configured
                     FIXTURES_SETUP consumer_built)
set_tests_properties(consumer_run PROPERTIES FIXTURES_REQUIRED consumer_built
                     PASS_REGULAR_EXPRESSION "motion,refresh_avg,max_mse_px,small_rotation_px")
