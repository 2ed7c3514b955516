# warpcheck::validate — the engine: metrics, experiments, sequences and refresh control, gains.
# Inside validate the layers run engine -> report/ -> front-ends (cli/, docs/design.md §1).
warpcheck_library(validate HEADER_DIR validate
  HEADERS
    experiment.h experiment_runner.h gain.h metrics.h refresh_predictor.h run_metadata.h
    sequence.h validation.h warp.h image_metrics.h image_warp.h covisibility.h phase_profile.h
    subprocess_warp.h plugin_warp.h warp_plugin.h
  SOURCES
    experiment.cpp experiment_runner.cpp gain.cpp metrics.cpp refresh_predictor.cpp
    run_metadata.cpp sequence.cpp validation.cpp warp.cpp image_metrics.cpp image_warp.cpp
    covisibility.cpp phase_profile.cpp subprocess_warp.cpp plugin_warp.cpp frame_depth_store.cpp
  PUBLIC warpcheck::flow
  PRIVATE OpenImageIO::OpenImageIO ${CMAKE_DL_LIBS})
# The metrics pass (metrics.cpp): sqrt vectorises only without errno (no value changes), and the
# AAE's acos is glibc's vector libmvec where there is one (docs/metrics-notes.md).
set_source_files_properties(metrics.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
find_library(WARPCHECK_LIBMVEC mvec)
if(WARPCHECK_LIBMVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_link_libraries(warpcheck_validate PRIVATE mvec)
  set_source_files_properties(metrics.cpp PROPERTIES COMPILE_DEFINITIONS WARPCHECK_HAVE_LIBMVEC)
endif()
target_compile_definitions(warpcheck_validate PRIVATE
  WARPCHECK_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
  WARPCHECK_INSTALLED_SCENES_DIR="${CMAKE_INSTALL_FULL_DATADIR}/warpcheck/scenes")

# What a `--plugin` needs and nothing else: the C header <warpcheck/validate/warp_plugin.h>
# (installed with the library's headers above), as warpcheck::warp_plugin.
add_library(warpcheck_warp_plugin INTERFACE)
add_library(warpcheck::warp_plugin ALIAS warpcheck_warp_plugin)
set_target_properties(warpcheck_warp_plugin PROPERTIES EXPORT_NAME warp_plugin)
target_include_directories(warpcheck_warp_plugin INTERFACE
  $<BUILD_INTERFACE:${WARPCHECK_BUILD_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS warpcheck_warp_plugin EXPORT warpcheckTargets)

add_subdirectory(report)
add_subdirectory(sweep)
add_subdirectory(cli)
if(WARPCHECK_PYTHON_FOUND)
  add_subdirectory(python)
endif()
