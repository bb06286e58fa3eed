# Cloth simulator tests: every test_*.cpp here is its own GoogleTest binary.
file(GLOB SIMULCAP_CLOTH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${SIMULCAP_CLOTH_TESTS})
  get_filename_component(name ${src} NAME_WE)
  simulcap_test(${name} SOURCES ${src} DEPS simulcap_cloth TBB::tbb)
  target_compile_definitions(${name} PRIVATE
    SIMULCAP_CMU_DIR="${PROJECT_SOURCE_DIR}/datasets/body/cmu")
endforeach()
