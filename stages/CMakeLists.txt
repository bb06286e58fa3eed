# One executable per stage (simulcap-<name>, in build/bin/). A stage folder holds only
# main.cpp: argument parsing, I/O and calls into libcore.
file(GLOB SIMULCAP_STAGE_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${SIMULCAP_STAGE_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
