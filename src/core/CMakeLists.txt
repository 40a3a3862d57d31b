dlppf_library(dlppf_core
  SOURCES camera.cc error.cc file_io.cc kdtree.cc mesh.cc normals.cc normals_pcl.cc ply.cc
          point_cloud.cc pose.cc provenance.cc
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS nanoflann::nanoflann ${PCL_LIBRARIES})
target_include_directories(dlppf_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(dlppf_core PRIVATE ${PCL_DEFINITIONS})
