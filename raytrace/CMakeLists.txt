# warpcheck::raytrace, in three rooms:
#   io/      file machinery every layer uses: strict JSON, input files and errors, atomic files
#            and staged directories, EXR and image I/O, library stderr capture, huge pages;
#   scene/   the scene description and the geometry it builds: terrain (heightfield and its
#            exact tracer), forests, meshes read through assimp (mesh_loader), the Embree
#            scene and its RAII handles;
#   render/  camera, packet renderer, shading, frame buffers.
warpcheck_library(raytrace HEADER_DIR raytrace
  HEADERS
    io/atomic_file.h io/exr_io.h io/file_extension.h io/foreign_text.h io/huge_page_allocator.h
    io/image_io.h io/input_error.h io/input_file.h io/library_stderr.h io/staged_directory.h
    io/strict_json.h io/termination.h
    scene/embree_handles.h scene/exact_fallback.h scene/forest.h scene/heightfield.h
    scene/heightfield_tracer.h scene/mesh.h scene/mesh_loader.h scene/object_motion.h
    scene/scene.h scene/scene_desc.h scene/scene_object.h
    render/camera.h render/frame.h render/renderer.h render/shading.h
  SOURCES
    io/atomic_file.cpp io/exr_io.cpp io/file_extension.cpp io/foreign_text.cpp io/image_io.cpp
    io/input_error.cpp io/input_file.cpp io/library_stderr.cpp io/staged_directory.cpp
    io/strict_json.cpp io/termination.cpp
    scene/embree_handles.cpp scene/forest.cpp scene/heightfield.cpp scene/heightfield_tracer.cpp
    scene/mesh.cpp scene/mesh_loader.cpp scene/object_motion.cpp scene/scene.cpp
    scene/scene_desc.cpp scene/scene_object.cpp
    render/camera.cpp render/frame.cpp render/renderer.cpp render/shading.cpp
  PUBLIC embree glm::glm nlohmann_json::nlohmann_json fmt::fmt TBB::tbb warpcheck_flags
  PRIVATE OpenEXR::OpenEXR Imath::Imath OpenImageIO::OpenImageIO assimp::assimp)
