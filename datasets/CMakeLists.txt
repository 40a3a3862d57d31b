dlppf_library(dlppf_datasets
  SOURCES bop_dataset.cc bop_images.cc bop_json.cc json_util.cc model_info.cc results.cc
          preview.cc visibility.cc
  PUBLIC_DEPS dlppf_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
               OpenEXR::OpenEXR)
target_include_directories(dlppf_datasets SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The nine-object catalogue of the paper's Table 1 (procedural meshes), on top of the BOP data model.
add_subdirectory(objects)
