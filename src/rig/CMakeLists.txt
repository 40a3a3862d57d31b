dlppf_library(dlppf_rig
  SOURCES calibration_sim.cc collect.cc detector_data.cc protocol.cc protocol_rig.cc recorded.cc recording_dataset.cc sim_rig.cc sim_session.cc
  PUBLIC_DEPS dlppf_calibration dlppf_sim dlppf_objects dlppf_datasets dlppf_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
