oat_module(sensor SOURCES calibration.cc dataset.cc kalibr.cc DEPS oat::common)

oat_test(sensor_test SOURCES dataset_test.cc kalibr_test.cc DEPS oat::sensor)
