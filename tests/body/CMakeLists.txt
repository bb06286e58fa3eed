# Body model tests: every test_*.cpp here is its own GoogleTest binary (several engineers
# add files here; no edits to this file are needed).
file(GLOB SIMULCAP_BODY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${SIMULCAP_BODY_TESTS})
  get_filename_component(name ${src} NAME_WE)
  simulcap_test(${name} SOURCES ${src}
                DEPS simulcap_body simulcap_io simulcap_render simulcap_stage)
  target_compile_definitions(${name} PRIVATE
    SIMULCAP_CMU_DIR="${PROJECT_SOURCE_DIR}/datasets/body/cmu")
endforeach()

# The Ceres adapter of the pose prior is header-only; its test links Ceres.
if(TARGET test_pose_prior_ceres)
  target_link_libraries(test_pose_prior_ceres PRIVATE Ceres::ceres)
endif()
