add_executable(dlppf main.cc args.cc cmd_bench.cc cmd_calibrate.cc cmd_collect.cc cmd_dataset.cc cmd_detect.cc cmd_estimate.cc cmd_eval.cc cmd_grasp.cc cmd_objects.cc cmd_ppf.cc cmd_render.cc cmd_results.cc cmd_rig.cc cmd_serve.cc cmd_simulate.cc cmd_sweep.cc cmd_vis.cc progress.cc server_args.cc)
target_include_directories(dlppf PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(dlppf PRIVATE dlppf_grasp_trials dlppf_sweep dlppf_server dlppf_pipeline dlppf_eval dlppf_ppf dlppf_rig dlppf_calibration dlppf_detect dlppf_sim dlppf_objects dlppf_datasets dlppf_core)
target_compile_options(dlppf PRIVATE -Wall -Wextra)
