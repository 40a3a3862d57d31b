dlppf_test(detect_test SOURCES ooidh_test.cc compact_decode_test.cc DEPS dlppf_detect)
