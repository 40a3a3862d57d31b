dlppf_test(ppf_test SOURCES ppf_test.cc DEPS dlppf_ppf dlppf_objects)
dlppf_test(ppf_sensor_test SOURCES ppf_sensor_test.cc DEPS dlppf_ppf dlppf_sim dlppf_objects
           SLOW "PpfRealScanTest.*")
