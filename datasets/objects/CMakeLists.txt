dlppf_library(dlppf_objects
  SOURCES catalogue.cc import.cc mesher.cc sdf.cc shapes.cc object_set.cc
  PUBLIC_DEPS dlppf_datasets dlppf_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# The lmo set's default folder ($DLPPF_LMO_DIR overrides it at run time).
set_source_files_properties(object_set.cc PROPERTIES
  COMPILE_DEFINITIONS "DLPPF_DEFAULT_LMO_DIR=\"${PROJECT_SOURCE_DIR}/../shared/data/lmo\"")
