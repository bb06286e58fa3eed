# Metric kernel tests: every test_*.cpp here is its own GoogleTest binary.
file(GLOB SIMULCAP_EVAL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${SIMULCAP_EVAL_TESTS})
  get_filename_component(name ${src} NAME_WE)
  simulcap_test(${name} SOURCES ${src} DEPS simulcap_eval TBB::tbb)
endforeach()
