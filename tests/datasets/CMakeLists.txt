# GoogleTest suites of datasets/ (BOP I/O, visibility, result files). The object catalogue in
# datasets/objects has its own tests.
dlppf_test(dlppf_datasets_tests
  SOURCES bop_dataset_test.cc bop_images_test.cc bop_json_test.cc detections_test.cc
          malformed_input_test.cc results_test.cc visibility_test.cc
  DEPS dlppf_datasets dlppf_core)
