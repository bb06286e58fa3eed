# Shared compile settings for the project's own targets.

add_library(simulcap_options INTERFACE)
target_compile_options(simulcap_options INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wno-unused-parameter>)
if(SIMULCAP_NATIVE)
  target_compile_options(simulcap_options INTERFACE -march=native)
endif()
if(SIMULCAP_SANITIZE)
  target_compile_options(simulcap_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(simulcap_options INTERFACE -fsanitize=address,undefined)
endif()

# simulcap_module(NAME folder SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One static library per libcore concept folder.
function(simulcap_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT M_SOURCES)  # header-only so far
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR}/libcore)
    target_link_libraries(${name} INTERFACE simulcap_options ${M_PUBLIC_DEPS})
    return()
  endif()
  add_library(${name} STATIC ${M_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/libcore)
  target_link_libraries(${name} PUBLIC simulcap_options ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
endfunction()

# simulcap_stage(NAME main.cpp DEPS ...): an executable simulcap-NAME in build/bin.
function(simulcap_stage name)
  cmake_parse_arguments(S "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(simulcap-${name} ${S_SOURCES})
  target_link_libraries(simulcap-${name} PRIVATE simulcap_options ${S_DEPS})
endfunction()

# simulcap_test(NAME SOURCES ... DEPS ... [FIXTURE name]): a GoogleTest binary registered
# with ctest. FIXTURE names a shared synthetic sequence (simulcap_synth_fixture in
# tests/CMakeLists.txt) that every test of the binary needs: ctest generates it first and
# passes its folder's parent as SIMULCAP_FIXTURE_DIR (tests/support/SynthFixture.h).
function(simulcap_test name)
  cmake_parse_arguments(T "" "FIXTURE" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE simulcap_options ${T_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    SIMULCAP_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
    SIMULCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  include(GoogleTest)
  if(T_FIXTURE)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300
                         FIXTURES_REQUIRED ${T_FIXTURE}
                         ENVIRONMENT SIMULCAP_FIXTURE_DIR=${SIMULCAP_FIXTURE_DIR})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

# simulcap_synth_fixture(NAME PRESET SEED): a CTest fixture NAME whose setup test writes
# `simulcap-synth --preset PRESET --seed SEED` into ${SIMULCAP_FIXTURE_DIR}/NAME once per
# ctest run (only when a selected test requires it) and whose cleanup test removes it.
# Keep tests/support/SynthFixture.h's SynthFixtureSpec of the same name in step.
function(simulcap_synth_fixture name preset seed)
  set(dir ${SIMULCAP_FIXTURE_DIR}/${name})
  add_test(NAME fixture.${name}.setup
           COMMAND ${CMAKE_COMMAND} -DSYNTH=$<TARGET_FILE:simulcap-synth> -DPRESET=${preset}
                   -DSEED=${seed} -DOUT=${dir} -P ${PROJECT_SOURCE_DIR}/cmake/SynthFixture.cmake)
  set_tests_properties(fixture.${name}.setup PROPERTIES FIXTURES_SETUP ${name} TIMEOUT 900)
  add_test(NAME fixture.${name}.cleanup COMMAND ${CMAKE_COMMAND} -E rm -rf ${dir})
  set_tests_properties(fixture.${name}.cleanup PROPERTIES FIXTURES_CLEANUP ${name})
endfunction()

# simulcap_folder_tests(DEPS ...): every test_*.cpp of the calling folder becomes its own
# GoogleTest binary (simulcap_test, named after the file), with SIMULCAP_CMU_DIR pointing at
# the project's CMU clips. New test files need no edit of the folder's CMakeLists.txt.
function(simulcap_folder_tests)
  cmake_parse_arguments(F "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    simulcap_test(${name} SOURCES ${src} DEPS ${F_DEPS})
    target_compile_definitions(${name} PRIVATE
      SIMULCAP_CMU_DIR="${PROJECT_SOURCE_DIR}/datasets/body/cmu")
  endforeach()
endfunction()
