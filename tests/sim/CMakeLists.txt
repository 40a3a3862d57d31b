dlppf_test(sim_test SOURCES renderer_test.cc sensors_test.cc DEPS dlppf_sim)
