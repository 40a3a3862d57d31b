find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc dnn)
dlppf_library(dlppf_detect
  SOURCES compact_detector.cc ooidh.cc
  PUBLIC_DEPS dlppf_datasets dlppf_core
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_dnn nlohmann_json::nlohmann_json)
target_include_directories(dlppf_detect SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
