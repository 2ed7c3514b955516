# warpcheck::flow — camera paths, motion, ground truth, depth-image warp, linearized flow,
# splatting, flow file I/O. flow_formats.h, vector_rows.h and linearized_rows.h are internal (not
# installed): the per-format entry points behind flow_io.h, the per-ISA row loops, and one row of
# the linearized flow for the metrics that evaluate it on the fly.
warpcheck_library(flow HEADER_DIR flow
  HEADERS
    camera_path.h commanded_motion.h dataset.h depth_image_warp.h flow_field.h flow_io.h
    ground_truth.h linearized_flow.h motion.h object_flow.h pair_truth.h splat.h vector_isa.h
  SOURCES
    camera_path.cpp commanded_motion.cpp dataset.cpp depth_image_warp.cpp flow_field.cpp
    flow_exr.cpp flow_flo.cpp flow_formats.cpp flow_io.cpp flow_kitti.cpp flow_npy.cpp
    flow_pfm.cpp ground_truth.cpp linearized_flow.cpp motion.cpp object_flow.cpp pair_truth.cpp
    splat.cpp
    vector_isa.cpp
  PUBLIC warpcheck::raytrace
  PRIVATE OpenImageIO::OpenImageIO)
