dlppf_test(objects_test SOURCES catalogue_test.cc import_test.cc object_set_test.cc DEPS dlppf_objects
           SLOW "SymmetryDetectionTest.AgreesWithTheCataloguesAnnotations")
