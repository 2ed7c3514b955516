# warpcheck::flow — camera paths, motion, ground truth, depth-image warp, linearized flow,
# splatting, flow file I/O.
set(WARPCHECK_FLOW_HEADERS
  camera_path.h commanded_motion.h dataset.h depth_image_warp.h flow_field.h flow_io.h ground_truth.h linearized_flow.h
  motion.h splat.h vector_isa.h)
# flow_formats.h is internal to the library (not installed): the per-format entry points behind
# flow_io.h, one file per format.
add_library(warpcheck_flow
  camera_path.cpp commanded_motion.cpp dataset.cpp depth_image_warp.cpp flow_field.cpp
  flow_exr.cpp flow_flo.cpp flow_formats.cpp flow_io.cpp flow_kitti.cpp flow_npy.cpp flow_pfm.cpp
  ground_truth.cpp linearized_flow.cpp motion.cpp splat.cpp vector_isa.cpp)
add_library(warpcheck::flow ALIAS warpcheck_flow)
set_target_properties(warpcheck_flow PROPERTIES EXPORT_NAME flow OUTPUT_NAME warpcheck_flow)
target_include_directories(warpcheck_flow PUBLIC
  $<BUILD_INTERFACE:${WARPCHECK_BUILD_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(warpcheck_flow
  PUBLIC warpcheck::raytrace
  PRIVATE OpenImageIO::OpenImageIO warpcheck_warnings)
install(TARGETS warpcheck_flow EXPORT warpcheckTargets)
install(FILES ${WARPCHECK_FLOW_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/warpcheck/flow)
