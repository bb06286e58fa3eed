# Sequence generators and importers that are not capture kernels.
file(GLOB SIMULCAP_SYNTH_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/synth/*.cpp)
add_library(simulcap_datasets STATIC testscene/TestScene.cpp ${SIMULCAP_SYNTH_SRC})
target_include_directories(simulcap_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(simulcap_datasets PUBLIC simulcap_options simulcap_camera simulcap_mesh
                      simulcap_body simulcap_cloth simulcap_garment simulcap_base opencv_core
                      PRIVATE simulcap_render opencv_imgproc TBB::tbb)
