# GoogleTest suites, one folder per libcore concept plus end-to-end stage tests (tests/stages).

# Synthetic sequences shared by the tests of one ctest run (CTest fixtures, generated once
# when a selected test needs them; tests/support/SynthFixture.h). `tiny` (67 frames, 1 s
# turn) for the generator's own checks; `short` (3 s turn-around, about 4 degrees per
# frame as the paper's subjects turn) for stage tests that need a realistic turn.
set(SIMULCAP_FIXTURE_DIR ${CMAKE_BINARY_DIR}/test-fixtures)
simulcap_synth_fixture(synth-tiny tiny 3)
simulcap_synth_fixture(synth-short short 4)

file(GLOB SIMULCAP_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${SIMULCAP_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
