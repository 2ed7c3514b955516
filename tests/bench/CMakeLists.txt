find_package(benchmark REQUIRED)
# Benchmarks are built, not run by ctest (speed is never asserted in a test, docs/design.md §7).
foreach(b bench_render bench_flow)
  add_executable(${b} ${b}.cpp)
  target_link_libraries(${b} PRIVATE warpcheck::flow benchmark::benchmark warpcheck_warnings)
  target_compile_definitions(${b} PRIVATE WARPCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# The metrics pass (validate) is measured beside the models in bench_flow.
target_link_libraries(bench_flow PRIVATE warpcheck::validate)
