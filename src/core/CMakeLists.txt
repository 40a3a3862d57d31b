dlppf_library(dlppf_core
  SOURCES camera.cc depth_filter.cc error.cc file_io.cc kdtree.cc mesh.cc mesh_io.cc normals.cc normals_pcl.cc planes.cc ply.cc
          point_cloud.cc pose.cc pose_json.cc provenance.cc
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS nanoflann::nanoflann ${PCL_LIBRARIES})
target_include_directories(dlppf_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(dlppf_core PRIVATE ${PCL_DEFINITIONS})

# The revision the binaries are built from (provenance.cc), regenerated at every build.
set(DLPPF_REVISION_HEADER ${CMAKE_BINARY_DIR}/generated/dlppf_revision.h)
add_custom_target(dlppf_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${DLPPF_REVISION_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/Revision.cmake
  BYPRODUCTS ${DLPPF_REVISION_HEADER}
  COMMENT "git revision")
add_dependencies(dlppf_core dlppf_revision)
target_include_directories(dlppf_core PRIVATE ${CMAKE_BINARY_DIR}/generated)
