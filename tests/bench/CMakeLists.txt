find_package(benchmark REQUIRED)
# Benchmarks are built, not run by ctest (speed is never asserted in a test, docs/design.md §7).
foreach(b bench_render bench_flow bench_moving)
  add_executable(${b} ${b}.cpp)
  target_link_libraries(${b} PRIVATE warpcheck::flow benchmark::benchmark warpcheck_warnings)
  target_compile_definitions(${b} PRIVATE WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${b} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endforeach()

# `warpcheck validate` per pair and its parts (reading the files, the metrics).
add_executable(bench_validate bench_validate.cpp)
target_link_libraries(bench_validate PRIVATE warpcheck::validate benchmark::benchmark warpcheck_warnings)
target_compile_definitions(bench_validate PRIVATE WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Image mode of `warpcheck validate` (needs the validate layer).
add_executable(bench_image_metrics bench_image_metrics.cpp)
target_link_libraries(bench_image_metrics PRIVATE warpcheck::validate benchmark::benchmark
                                                  warpcheck_warnings)
target_compile_definitions(bench_image_metrics PRIVATE WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The sweep layer against one sweep job (docs/sweeps.md "Scaling").
add_executable(bench_sweep bench_sweep.cpp)
target_link_libraries(bench_sweep PRIVATE warpcheck::sweep benchmark::benchmark warpcheck_warnings)
target_compile_definitions(bench_sweep PRIVATE WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The metrics pass (validate) is measured beside the models in bench_flow.
target_link_libraries(bench_flow PRIVATE warpcheck::validate)
