# GoogleTest suites of src/core.
dlppf_test(dlppf_core_tests
  SOURCES camera_test.cc depth_filter_test.cc file_io_test.cc kdtree_test.cc mesh_test.cc normals_test.cc planes_test.cc ply_test.cc
          point_cloud_test.cc pose_test.cc
  DEPS dlppf_core)
