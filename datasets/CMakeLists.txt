# Sequence generators and importers that are not capture kernels.
add_library(simulcap_datasets STATIC testscene/TestScene.cpp)
target_include_directories(simulcap_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(simulcap_datasets PUBLIC simulcap_options simulcap_camera opencv_core
                      PRIVATE opencv_imgproc)
