find_package(embree 3 REQUIRED)
dlppf_library(dlppf_sim
  SOURCES render_scene.cc renderer.cc sensors.cc set_pieces.cc
  PUBLIC_DEPS dlppf_core Threads::Threads
  PRIVATE_DEPS embree)
