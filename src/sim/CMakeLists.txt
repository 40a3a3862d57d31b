find_package(embree 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d)
dlppf_library(dlppf_sim
  SOURCES render_scene.cc renderer.cc sensors.cc set_pieces.cc stereo_sgbm.cc
  PUBLIC_DEPS dlppf_core Threads::Threads
  PRIVATE_DEPS embree opencv_core opencv_imgproc opencv_calib3d)
target_include_directories(dlppf_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
