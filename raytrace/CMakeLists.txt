# warpcheck::raytrace — scene files, terrain and forests, Embree scene, camera, renderer,
# frame buffers, EXR and image I/O.
set(WARPCHECK_RAYTRACE_HEADERS
  atomic_file.h camera.h embree_handles.h exact_fallback.h exr_io.h forest.h frame.h heightfield.h
  heightfield_tracer.h image_io.h input_error.h renderer.h scene.h scene_desc.h shading.h
  strict_json.h)
add_library(warpcheck_raytrace
  atomic_file.cpp camera.cpp embree_handles.cpp exr_io.cpp forest.cpp frame.cpp heightfield.cpp
  heightfield_tracer.cpp image_io.cpp input_error.cpp renderer.cpp scene.cpp scene_desc.cpp
  shading.cpp strict_json.cpp)
add_library(warpcheck::raytrace ALIAS warpcheck_raytrace)
set_target_properties(warpcheck_raytrace PROPERTIES EXPORT_NAME raytrace OUTPUT_NAME warpcheck_raytrace)
target_include_directories(warpcheck_raytrace PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/warpcheck/raytrace>)
target_link_libraries(warpcheck_raytrace
  PUBLIC embree glm::glm nlohmann_json::nlohmann_json fmt::fmt TBB::tbb warpcheck_flags
  PRIVATE OpenEXR::OpenEXR Imath::Imath OpenImageIO::OpenImageIO warpcheck_warnings)
install(TARGETS warpcheck_raytrace EXPORT warpcheckTargets)
install(FILES ${WARPCHECK_RAYTRACE_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/warpcheck/raytrace)
