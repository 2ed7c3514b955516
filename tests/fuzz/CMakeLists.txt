# libFuzzer targets for the parsers we own (docs/design.md §8). Built only with
# -DWARPCHECK_BUILD_FUZZ=ON and clang: `cmake --preset fuzz && cmake --build --preset fuzz`.
# Run e.g. `build/fuzz/tests/fuzz/fuzz_flo -max_total_time=60 tests/fuzz/corpus/fuzz_flo`
# (copy the corpus first if new inputs should not land in the repo; see docs/flow-io-notes.md).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "WARPCHECK_BUILD_FUZZ=ON needs clang (libFuzzer); use the 'fuzz' preset")
endif()

# Coverage feedback must reach the parsers inside the libraries, not just the fuzz entry points:
# instrument the four libraries (this build directory only) and make everything that links them
# link the sanitizer runtimes. -fno-sanitize-recover turns every UBSan report into a finding.
set(WARPCHECK_FUZZ_SANITIZERS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all)
foreach(library warpcheck_raytrace warpcheck_flow warpcheck_validate warpcheck_report)
  target_compile_options(${library} PRIVATE ${WARPCHECK_FUZZ_SANITIZERS} -fno-omit-frame-pointer)
  target_link_options(${library} INTERFACE ${WARPCHECK_FUZZ_SANITIZERS})
endforeach()

# warpcheck_fuzzer(<name> <library>): tests/fuzz/<name>.cpp, seed corpus tests/fuzz/corpus/<name>/.
function(warpcheck_fuzzer name library)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${library} warpcheck_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

warpcheck_fuzzer(fuzz_flo warpcheck::flow)
warpcheck_fuzzer(fuzz_npy warpcheck::flow)
warpcheck_fuzzer(fuzz_pfm warpcheck::flow)
warpcheck_fuzzer(fuzz_scene_json warpcheck::raytrace)
warpcheck_fuzzer(fuzz_camera_path warpcheck::flow)
warpcheck_fuzzer(fuzz_experiment warpcheck::validate)
warpcheck_fuzzer(fuzz_json_text warpcheck::raytrace)
warpcheck_fuzzer(fuzz_camera warpcheck::raytrace)
warpcheck_fuzzer(fuzz_dataset_index warpcheck::flow)
warpcheck_fuzzer(fuzz_results warpcheck::report)
