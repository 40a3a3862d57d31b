dlppf_test(objects_test SOURCES catalogue_test.cc DEPS dlppf_objects)
