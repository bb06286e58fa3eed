# SimulCap-C++ superbuild: every target is defined under its own folder.
cmake_minimum_required(VERSION 3.20)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}" CACHE STRING "")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}" CACHE STRING "")
endif()

project(SimulCap VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SIMULCAP_NATIVE "Compile with -march=native (not portable)" OFF)
option(SIMULCAP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SIMULCAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SIMULCAP_BUILD_BENCH "Build the Google Benchmark kernels (tests/bench)" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SimulCapDependencies)
include(SimulCapTargets)

add_subdirectory(libcore)
add_subdirectory(datasets)
add_subdirectory(stages)
if(SIMULCAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
