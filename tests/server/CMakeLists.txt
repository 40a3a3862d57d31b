dlppf_test(server_test SOURCES service_test.cc DEPS dlppf_server)
