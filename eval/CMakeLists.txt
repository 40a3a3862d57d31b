dlppf_library(dlppf_eval
  SOURCES gt_results.cc metrics.cc report.cc scoring.cc
  PUBLIC_DEPS dlppf_datasets dlppf_core
  PRIVATE_DEPS dlppf_sim nanoflann::nanoflann nlohmann_json::nlohmann_json)
