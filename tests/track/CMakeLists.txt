# The articulated body tracker (libcore/track): each test_*.cpp is its own binary.
simulcap_folder_tests(DEPS simulcap_track simulcap_scene simulcap_eval simulcap_body simulcap_render simulcap_camera)
if(TARGET test_tracking_terms)
  target_link_libraries(test_tracking_terms PRIVATE Ceres::ceres)
endif()
