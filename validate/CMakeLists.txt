# warpcheck::validate — the engine: metrics, experiments, sequences and refresh control, gains.
# Inside validate the layers run engine -> report/ -> front-ends (cli/, docs/design.md §1).
warpcheck_library(validate HEADER_DIR validate
  HEADERS
    experiment.h experiment_runner.h gain.h metrics.h refresh_predictor.h run_metadata.h
    sequence.h validation.h warp.h
    phase_profile.h
  SOURCES
    experiment.cpp experiment_runner.cpp gain.cpp metrics.cpp refresh_predictor.cpp
    run_metadata.cpp sequence.cpp validation.cpp warp.cpp
    phase_profile.cpp
  PUBLIC warpcheck::flow)
target_compile_definitions(warpcheck_validate PRIVATE
  WARPCHECK_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
  WARPCHECK_INSTALLED_SCENES_DIR="${CMAKE_INSTALL_FULL_DATADIR}/warpcheck/scenes")

add_subdirectory(report)
add_subdirectory(cli)
