# All third-party dependencies come from Debian packages (scripts/setup.sh installs them).
# Heavy headers (CGAL, OpenVDB, Ceres) are linked PRIVATE to the libcore modules that
# need them so that they never leak into widely included headers.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenEXR REQUIRED CONFIG)
find_package(Threads REQUIRED)

# CGAL ships a FindOpenMesh.cmake that shadows OpenMesh's own config: ask for CONFIG.
find_package(OpenMesh REQUIRED CONFIG)
find_package(CGAL REQUIRED)
find_package(Ceres REQUIRED)
find_package(TinyGLTF REQUIRED CONFIG)

# OpenVDB's find module lives in libopenvdb-dev's own cmake folder, off the default path.
find_path(SIMULCAP_OPENVDB_MODULE_DIR FindOpenVDB.cmake
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB /usr/lib/cmake/OpenVDB
        /usr/local/lib/cmake/OpenVDB
  NO_DEFAULT_PATH)
if(NOT SIMULCAP_OPENVDB_MODULE_DIR)
  message(FATAL_ERROR "FindOpenVDB.cmake not found: install libopenvdb-dev (scripts/setup.sh)")
endif()
list(APPEND CMAKE_MODULE_PATH ${SIMULCAP_OPENVDB_MODULE_DIR})
find_package(OpenVDB REQUIRED)

# tinygltf includes stb_image*.h without the stb/ prefix that Debian's libstb-dev uses.
find_path(SIMULCAP_STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)

if(SIMULCAP_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(SIMULCAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
