find_package(benchmark REQUIRED)
# Benchmarks are built, not run by ctest (speed is never asserted in a test, docs/design.md §7).
foreach(b bench_render bench_flow)
  add_executable(${b} ${b}.cpp)
  target_link_libraries(${b} PRIVATE warpcheck::flow benchmark::benchmark warpcheck_warnings)
  target_compile_definitions(${b} PRIVATE WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# `warpcheck validate` per pair and its parts (reading the files, the metrics).
add_executable(bench_validate bench_validate.cpp)
target_link_libraries(bench_validate PRIVATE warpcheck::validate benchmark::benchmark warpcheck_warnings)
target_compile_definitions(bench_validate PRIVATE WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
