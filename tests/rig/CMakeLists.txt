dlppf_test(rig_test SOURCES collect_test.cc protocol_test.cc protocol_rig_test.cc recorded_test.cc detector_data_test.cc sim_rig_test.cc DEPS dlppf_rig
           SLOW "ProtocolTest.*:DetectorDataTest.*")
