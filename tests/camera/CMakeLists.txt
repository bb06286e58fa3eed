simulcap_test(test_camera SOURCES test_camera.cpp DEPS simulcap_camera TBB::tbb)
