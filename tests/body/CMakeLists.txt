# Body model tests: every test_*.cpp here is its own GoogleTest binary (several engineers
# add files here; no edits to this file are needed).
simulcap_folder_tests(DEPS simulcap_body simulcap_io simulcap_render simulcap_stage)

# The Ceres adapter of the pose prior is header-only; its test links Ceres.
if(TARGET test_pose_prior_ceres)
  target_link_libraries(test_pose_prior_ceres PRIVATE Ceres::ceres)
endif()
