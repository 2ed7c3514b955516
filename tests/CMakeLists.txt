find_package(GTest REQUIRED)
include(GoogleTest)

# warpcheck_test(<name> <library> <sources...>): one GoogleTest binary registered with ctest.
# Tests find inputs through WARPCHECK_SOURCE_DIR and the CLI through WARPCHECK_EXE.
function(warpcheck_test name library)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${library} GTest::gtest_main GTest::gmock
                                        OpenImageIO::OpenImageIO OpenEXR::OpenEXR warpcheck_warnings)
  target_compile_definitions(${name} PRIVATE
    WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    WARPCHECK_EXE="$<TARGET_FILE:warpcheck>")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  add_dependencies(${name} warpcheck)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(raytrace)
add_subdirectory(flow)
add_subdirectory(validate)
add_subdirectory(plugin)
add_subdirectory(sweep)
add_subdirectory(cli)
add_subdirectory(consumer)
if(WARPCHECK_PYTHON_FOUND)
  add_subdirectory(python)
endif()
if(WARPCHECK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(WARPCHECK_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
