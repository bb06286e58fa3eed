# Google Benchmark binaries (build/bench/): speed is measured here, never in unit tests.
if(NOT SIMULCAP_BUILD_BENCH)
  return()
endif()
file(GLOB SIMULCAP_BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${SIMULCAP_BENCH_SRC})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(${name} PRIVATE simulcap_options simulcap_render simulcap_camera simulcap_body
                        simulcap_cloth simulcap_garment simulcap_mesh simulcap_scene simulcap_track simulcap_parse simulcap_volume benchmark::benchmark TBB::tbb)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  target_compile_definitions(${name} PRIVATE
    SIMULCAP_CMU_DIR="${PROJECT_SOURCE_DIR}/datasets/body/cmu"
    SIMULCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
