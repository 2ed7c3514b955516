# warpcheck::validate — the engine: metrics, experiments, sequences and refresh control, gains.
# Inside validate the layers run engine -> report/ -> front-ends (cli/, docs/design.md §1).
set(WARPCHECK_VALIDATE_HEADERS
  experiment.h experiment_runner.h gain.h metrics.h refresh_predictor.h run_metadata.h sequence.h)
add_library(warpcheck_validate
  experiment.cpp experiment_runner.cpp gain.cpp metrics.cpp refresh_predictor.cpp run_metadata.cpp
  sequence.cpp)
add_library(warpcheck::validate ALIAS warpcheck_validate)
set_target_properties(warpcheck_validate PROPERTIES EXPORT_NAME validate OUTPUT_NAME warpcheck_validate)
target_include_directories(warpcheck_validate PUBLIC
  $<BUILD_INTERFACE:${WARPCHECK_BUILD_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(warpcheck_validate PUBLIC warpcheck::flow PRIVATE warpcheck_warnings)
target_compile_definitions(warpcheck_validate PRIVATE
  WARPCHECK_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
  WARPCHECK_INSTALLED_SCENES_DIR="${CMAKE_INSTALL_FULL_DATADIR}/warpcheck/scenes")
install(TARGETS warpcheck_validate EXPORT warpcheckTargets)
install(FILES ${WARPCHECK_VALIDATE_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/warpcheck/validate)

add_subdirectory(report)
add_subdirectory(cli)
