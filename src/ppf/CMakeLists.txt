dlppf_library(dlppf_ppf
  SOURCES ppf_match.cc ppf_model.cc
  PUBLIC_DEPS dlppf_core)
