oat_module(config SOURCES trajectory_config.cc run_record.cc DEPS oat::trajectory oat::common)

oat_test(config_test SOURCES trajectory_config_test.cc DEPS oat::config)
