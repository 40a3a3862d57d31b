dlppf_test(pipeline_test SOURCES mapping_test.cc pipeline_test.cc working_distance_test.cc DEPS dlppf_pipeline)
