# A warp plugin built against the *installed* warpcheck: only the C header is needed
# (warpcheck::warp_plugin), no warpcheck library is linked.
cmake_minimum_required(VERSION 3.25)
project(warpcheck_example_plugin LANGUAGES C)
find_package(warpcheck REQUIRED)
add_library(example_plugin MODULE ../example_plugin.c)
target_link_libraries(example_plugin PRIVATE warpcheck::warp_plugin)
target_compile_options(example_plugin PRIVATE -ffp-contract=off)
set_target_properties(example_plugin PROPERTIES C_STANDARD 99 C_VISIBILITY_PRESET hidden)
