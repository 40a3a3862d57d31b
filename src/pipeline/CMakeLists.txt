dlppf_library(dlppf_pipeline
  SOURCES cloud_removal.cc mapping.cc move.cc pipeline.cc working_distance.cc
  PUBLIC_DEPS dlppf_rig dlppf_ppf dlppf_detect dlppf_calibration dlppf_datasets dlppf_core)
