dlppf_test(server_test SOURCES service_test.cc lease_test.cc DEPS dlppf_server dlppf_objects nlohmann_json::nlohmann_json
           SLOW "LeaseTest.TwoClientsConcurrentlyEachPoseBelongsToItsOwnCapture")
dlppf_test(server_guard_test SOURCES guard_test.cc DEPS dlppf_server)
dlppf_test(rig_protocol_test SOURCES rig_protocol_test.cc DEPS dlppf_server ${XMLRPC_PP} ${XMLRPC} ${XMLRPC_UTIL}
           SLOW "RemoteRigTest.AnswersAreCheckedBeforeUse")
