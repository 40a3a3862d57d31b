dlppf_test(grasp_test SOURCES grasp_test.cc DEPS dlppf_grasp SLOW "Grasp.PileIsDeterministicPerSeedAndStaysInTheBin")
