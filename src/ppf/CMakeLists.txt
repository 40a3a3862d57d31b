find_package(OpenCV 4 REQUIRED COMPONENTS core surface_matching)
dlppf_library(dlppf_ppf
  SOURCES estimator.cc estimators.cc opencv_ppf.cc pcl_ppf.cc ppf_match.cc ppf_model.cc
  PUBLIC_DEPS dlppf_datasets dlppf_core
  PRIVATE_DEPS opencv_core opencv_surface_matching ${PCL_LIBRARIES})
target_include_directories(dlppf_ppf SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_compile_definitions(dlppf_ppf PRIVATE ${PCL_DEFINITIONS})
