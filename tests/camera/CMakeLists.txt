simulcap_test(test_camera SOURCES test_camera.cpp DEPS simulcap_camera TBB::tbb)
simulcap_test(test_sensor_model SOURCES test_sensor_model.cpp DEPS simulcap_camera TBB::tbb)
