dlppf_library(dlppf_objects
  SOURCES catalogue.cc mesher.cc sdf.cc shapes.cc
  PUBLIC_DEPS dlppf_datasets dlppf_core)
