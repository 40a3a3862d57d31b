dlppf_test(eval_test SOURCES metrics_test.cc scoring_test.cc DEPS dlppf_eval dlppf_rig dlppf_sim dlppf_ppf
           SLOW "EstimateSplitTest.*")
dlppf_test(sweep_test SOURCES sweep_test.cc DEPS dlppf_sweep nlohmann_json::nlohmann_json
           SLOW "SweepTest.ShardsMergeIntoTheSingleRunsFiles:SweepTest.ResumeAfterKillGivesIdenticalResults")
dlppf_test(grasp_trials_test SOURCES grasp_trials_test.cc DEPS dlppf_grasp_trials dlppf_datasets
           SLOW "GraspTrials.SmallRunWritesTable6AndIsDeterministic:GraspTrials.SuctionCupRunsOnTheSamePiles:GraspTrials.PileCurveRunsEachSizeAndFindsTheCrossing:PileViews.*")
