dlppf_library(dlppf_ppf
  SOURCES estimator.cc ppf_match.cc ppf_model.cc
  PUBLIC_DEPS dlppf_datasets dlppf_core)
