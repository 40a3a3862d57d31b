find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d aruco imgproc)
dlppf_library(dlppf_calibration
  SOURCES ceres_util.cc charuco.cc hand_eye.cc io.cc pivot.cc placement.cc rig_calibration.cc turntable.cc uncertainty.cc
  PUBLIC_DEPS dlppf_core
  PRIVATE_DEPS Ceres::ceres opencv_core opencv_calib3d opencv_aruco opencv_imgproc nlohmann_json::nlohmann_json)
target_include_directories(dlppf_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
