find_package(Ceres 2.1 REQUIRED)
dlppf_test(calibration_test SOURCES calibration_test.cc DEPS dlppf_rig dlppf_calibration Ceres::ceres
           SLOW "SimulatedRigCalibrationTest.*")
dlppf_test(uncertainty_test SOURCES uncertainty_test.cc DEPS dlppf_calibration Ceres::ceres)
dlppf_test(rig_calibration_test SOURCES rig_calibration_test.cc DEPS dlppf_calibration)
