dlppf_test(detect_test SOURCES ooidh_test.cc DEPS dlppf_detect)
