dlppf_library(dlppf_eval
  SOURCES gt_info.cc gt_results.cc metrics.cc report.cc scoring.cc vis.cc
  PUBLIC_DEPS dlppf_datasets dlppf_core
  PRIVATE_DEPS dlppf_sim nanoflann::nanoflann nlohmann_json::nlohmann_json opencv_core opencv_imgproc)

# The distance sweep (the main job): above the pipeline, so in its own library; dlppf_eval stays light.
dlppf_library(dlppf_sweep
  SOURCES sweep_config.cc sweep_export.cc sweep_gt.cc sweep_journal.cc sweep_merge.cc sweep_report.cc sweep_rig.cc sweep_run.cc
          sweep_slurm.cc
  PUBLIC_DEPS dlppf_sim dlppf_core
  PRIVATE_DEPS dlppf_eval dlppf_pipeline dlppf_rig dlppf_detect dlppf_ppf dlppf_calibration dlppf_datasets
               dlppf_objects nlohmann_json::nlohmann_json Threads::Threads)

# The pick-and-place trials (Table 6): the pipeline on Bullet piles with a simulated 2F-85.
dlppf_library(dlppf_grasp_trials
  SOURCES grasp_trials.cc grasp_pile_curve.cc grasp_rig.cc grasp_pile_views.cc
  PUBLIC_DEPS dlppf_core
  PRIVATE_DEPS dlppf_grasp dlppf_pipeline dlppf_rig dlppf_sim dlppf_detect dlppf_ppf dlppf_datasets dlppf_objects
               opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
