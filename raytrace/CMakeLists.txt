# warpcheck::raytrace — scene files, terrain and forests, Embree scene, camera, renderer,
# frame buffers, EXR and image I/O.
warpcheck_library(raytrace HEADER_DIR raytrace
  HEADERS
    atomic_file.h camera.h embree_handles.h exact_fallback.h exr_io.h file_extension.h forest.h
    frame.h heightfield.h heightfield_tracer.h huge_page_allocator.h image_io.h input_error.h input_file.h
    library_stderr.h renderer.h scene.h scene_desc.h shading.h staged_directory.h strict_json.h
  SOURCES
    atomic_file.cpp camera.cpp embree_handles.cpp exr_io.cpp file_extension.cpp forest.cpp
    frame.cpp heightfield.cpp heightfield_tracer.cpp image_io.cpp input_error.cpp input_file.cpp
    library_stderr.cpp renderer.cpp scene.cpp scene_desc.cpp shading.cpp staged_directory.cpp
    strict_json.cpp
  PUBLIC embree glm::glm nlohmann_json::nlohmann_json fmt::fmt TBB::tbb warpcheck_flags
  PRIVATE OpenEXR::OpenEXR Imath::Imath OpenImageIO::OpenImageIO)
