set(WARPCHECK_METRICS_SOURCES metrics/metrics.cpp metrics/metrics_rows.cpp metrics/metrics_percentiles.cpp
  metrics/metrics_search_mean.cpp metrics/metrics_image.cpp)
# warpcheck::validate — the engine, in three rooms:
#   metrics/     flow and image statistics both jobs use;
#   experiment/  reproducing the paper: experiments, sequences, refresh control and its
#                predictors, gains, the phase profile, the search's depth store, run metadata;
#   warps/       judging a user's warp: the Warp interface and its adapters (flow files, images,
#                a program, a plugin, the built-in models), covisibility, image metrics,
#                validateDataset.
# Inside validate the layers run engine -> report/, sweep/ -> front-ends (cli/, python/;
# docs/design.md §1).
warpcheck_library(validate HEADER_DIR validate
  HEADERS
    metrics/metrics.h
    experiment/experiment.h experiment/experiment_runner.h experiment/frame_depth_store.h
    experiment/gain.h experiment/phase_profile.h experiment/refresh_predictor.h
    experiment/run_metadata.h experiment/sequence.h
    warps/command_words.h warps/covisibility.h warps/image_metrics.h warps/image_warp.h warps/isolated_plugin_warp.h
    warps/plugin_warp.h
    warps/subprocess_warp.h warps/validation.h warps/warp.h warps/warp_plugin.h
  SOURCES
    ${WARPCHECK_METRICS_SOURCES}
    experiment/experiment.cpp experiment/experiment_runner.cpp experiment/frame_depth_store.cpp
    experiment/gain.cpp experiment/phase_profile.cpp experiment/refresh_predictor.cpp
    experiment/run_metadata.cpp experiment/sequence.cpp
    warps/command_words.cpp warps/covisibility.cpp warps/image_metrics.cpp warps/image_warp.cpp
    warps/isolated_plugin_warp.cpp warps/plugin_warp.cpp
    warps/subprocess_warp.cpp warps/validation.cpp warps/warp.cpp
  PUBLIC warpcheck::flow
  PRIVATE OpenImageIO::OpenImageIO ${CMAKE_DL_LIBS})
# The metrics pass: sqrt vectorises only without errno (no value changes), and the AAE's acos is
# glibc's vector libmvec where there is one (docs/metrics-notes.md).
set_source_files_properties(${WARPCHECK_METRICS_SOURCES} PROPERTIES COMPILE_OPTIONS -fno-math-errno)
find_library(WARPCHECK_LIBMVEC mvec)
if(WARPCHECK_LIBMVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_link_libraries(warpcheck_validate PRIVATE mvec)
  set_source_files_properties(${WARPCHECK_METRICS_SOURCES} PROPERTIES COMPILE_DEFINITIONS WARPCHECK_HAVE_LIBMVEC)
endif()
target_compile_definitions(warpcheck_validate PRIVATE
  WARPCHECK_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
  WARPCHECK_INSTALLED_SCENES_DIR="${CMAKE_INSTALL_FULL_DATADIR}/warpcheck/scenes")

# What a `--plugin` needs and nothing else: the C header <warpcheck/validate/warps/warp_plugin.h>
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
