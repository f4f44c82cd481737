oat_module(config SOURCES observability_config.cc planning_config.cc simulation_config.cc
                          estimation_config.cc experiment_config.cc
                          trajectory_config.cc
           DEPS oat::experiment oat::estimation oat::sim oat::sensor oat::planning oat::objective oat::observability oat::trajectory oat::common)

oat_test(config_test SOURCES estimation_config_test.cc experiment_config_test.cc
                              observability_config_test.cc options_archive_test.cc
                              planning_config_test.cc
                              simulation_config_test.cc
                              trajectory_config_test.cc
         DEPS oat::config)
