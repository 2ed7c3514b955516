# The `warpcheck` executable: argument parsing and the terminal progress line over the
# libraries. Its code is a static library only so that tests/cli can link it; nothing here is
# installed but the executable.
add_library(warpcheck_cli STATIC
  cli_common.cpp cli_dataset.cpp cli_render.cpp cli_report.cpp cli_run.cpp cli_validate.cpp progress.cpp
  cli_sweep.cpp)
target_include_directories(warpcheck_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(warpcheck_cli PUBLIC warpcheck::report warpcheck::sweep CLI11::CLI11 PRIVATE warpcheck_warnings)

add_executable(warpcheck main.cpp)
target_link_libraries(warpcheck PRIVATE warpcheck_cli warpcheck_warnings)
install(TARGETS warpcheck EXPORT warpcheckTargets)
# Where it has always been built: build/<preset>/validate/warpcheck (README, setup.sh).
set_target_properties(warpcheck PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/validate)
