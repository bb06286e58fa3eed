# libcore: one static library per concept folder. Each folder's sources are globbed so a
# new kernel file needs no edit here; dependencies are declared per module, and the heavy
# ones (OpenVDB, CGAL, Ceres, OpenMesh, tinygltf) are PRIVATE wherever headers allow.

macro(simulcap_glob var folder)
  file(GLOB ${var} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
endmacro()

simulcap_glob(BASE_SRC base)
simulcap_glob(CONFIG_SRC config)
simulcap_module(simulcap_base SOURCES ${BASE_SRC} ${CONFIG_SRC}
  PUBLIC_DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(simulcap_base PRIVATE
  SIMULCAP_DEFAULT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")

simulcap_glob(STAGE_SRC stage)
simulcap_module(simulcap_stage SOURCES ${STAGE_SRC}
  PUBLIC_DEPS simulcap_base PRIVATE_DEPS TBB::tbb)
target_compile_definitions(simulcap_stage PRIVATE SIMULCAP_VERSION="${PROJECT_VERSION}")

simulcap_glob(MESH_SRC mesh)
simulcap_module(simulcap_mesh SOURCES ${MESH_SRC}
  PUBLIC_DEPS simulcap_base Eigen3::Eigen PRIVATE_DEPS CGAL::CGAL)

simulcap_glob(CAMERA_SRC camera)
simulcap_module(simulcap_camera SOURCES ${CAMERA_SRC}
  PUBLIC_DEPS simulcap_base Eigen3::Eigen opencv_core PRIVATE_DEPS opencv_imgproc TBB::tbb)

# scene: the world frame (floor.json), the floor of a depth frame and the person mask.
simulcap_glob(SCENE_SRC scene)
simulcap_module(simulcap_scene SOURCES ${SCENE_SRC}
  PUBLIC_DEPS simulcap_base simulcap_camera Eigen3::Eigen opencv_core PRIVATE_DEPS opencv_imgproc)

simulcap_glob(RENDER_SRC render)
simulcap_module(simulcap_render SOURCES ${RENDER_SRC}
  PUBLIC_DEPS simulcap_mesh simulcap_camera PRIVATE_DEPS TBB::tbb)

simulcap_glob(IMAGE_SRC image)
simulcap_module(simulcap_image SOURCES ${IMAGE_SRC}
  PUBLIC_DEPS simulcap_base opencv_core PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)

simulcap_glob(IO_SRC io)
simulcap_module(simulcap_io SOURCES ${IO_SRC}
  PUBLIC_DEPS simulcap_base simulcap_mesh simulcap_camera simulcap_image opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs OpenEXR::OpenEXR OpenMeshCore TinyGLTF::TinyGLTF
               TBB::tbb)

# tiny_gltf.h includes <stb_image.h>, which Debian's libstb-dev puts under stb/.
target_include_directories(simulcap_io SYSTEM PRIVATE ${SIMULCAP_STB_INCLUDE_DIR})

simulcap_glob(VOLUME_SRC volume)
# FuseStage.cpp (the run of stage fuse, shared by simulcap-fuse and simulcap-oracle fuse)
# reads sequences and writes an artifact: stage, io and render are its private deps.
simulcap_module(simulcap_volume SOURCES ${VOLUME_SRC}
  PUBLIC_DEPS simulcap_base simulcap_mesh simulcap_camera simulcap_body simulcap_scene OpenVDB::openvdb opencv_core
  PRIVATE_DEPS simulcap_image simulcap_stage simulcap_io simulcap_render opencv_imgproc TBB::tbb)

simulcap_glob(BODY_SRC body)
simulcap_module(simulcap_body SOURCES ${BODY_SRC}
  PUBLIC_DEPS simulcap_base simulcap_mesh Eigen3::Eigen opencv_core PRIVATE_DEPS simulcap_render TBB::tbb OpenVDB::openvdb CGAL::CGAL)

simulcap_glob(CLOTH_SRC cloth)
simulcap_module(simulcap_cloth SOURCES ${CLOTH_SRC}
  PUBLIC_DEPS simulcap_base simulcap_mesh simulcap_body Eigen3::Eigen PRIVATE_DEPS TBB::tbb)
# -ffp-contract=off: no fused multiply-add, so the kernels round alike in every build and
# on every CPU (ClothKernels.cpp picks AVX-512, AVX2 or SSE2 at run time). The loops
# vectorise only if sqrt need not set errno and a select may evaluate both arms (no FP
# traps are ever enabled); neither flag changes a result.
if(CLOTH_SRC)
  target_compile_options(simulcap_cloth PRIVATE
    -ffp-contract=off -fno-math-errno -fno-trapping-math)
  # Under -march=native the run-time clones (target_clones of x86-64-v4/v3/default) are
  # both unnecessary and harmful: a clone's target lacks some of the native features, so
  # GCC will not inline the native-compiled helpers (gather4, fastAtan2) into it and no
  # kernel loop vectorises (measured: sheet frame 10.3 ms -> 53 ms on 1 thread).
  if(SIMULCAP_NATIVE)
    target_compile_definitions(simulcap_cloth PRIVATE SIMULCAP_CLOTH_NO_CLONES)
  endif()
  # The module does not use CGAL: CGAL's CMake adds -frounding-math to its users, under
  # which GCC treats sqrt as a call that may read the rounding mode and vectorises no loop
  # that contains one (the kernels lost 5x that way). CGAL users live in libcore/garment
  # and libcore/mesh.
endif()

# garment: garment construction from the body's part labels, binding to the body's skinning
# and dressing on a posed body (CGAL: remeshing, AABB trees, inside tests).
simulcap_glob(GARMENT_SRC garment)
simulcap_module(simulcap_garment SOURCES ${GARMENT_SRC}
  PUBLIC_DEPS simulcap_base simulcap_mesh simulcap_body simulcap_cloth Eigen3::Eigen opencv_core
  PRIVATE_DEPS TBB::tbb CGAL::CGAL)

# track: the articulated body tracker (paper Sec. 4.1): depth observations, the energy's
# terms as Gauss-Newton rows, the per-frame ICP kernel.
simulcap_glob(TRACK_SRC track)
simulcap_module(simulcap_track SOURCES ${TRACK_SRC}
  PUBLIC_DEPS simulcap_base simulcap_camera simulcap_body simulcap_render Eigen3::Eigen opencv_core
  PRIVATE_DEPS simulcap_image opencv_imgproc TBB::tbb)

# parse: garment labels per frame (paper Sec. 3): the body-part prior of the first frame,
# the K-means colour model, per-pixel classification and the clean-up.
simulcap_glob(PARSE_SRC parse)
simulcap_module(simulcap_parse SOURCES ${PARSE_SRC}
  PUBLIC_DEPS simulcap_base simulcap_camera simulcap_body simulcap_io Eigen3::Eigen opencv_core
  PRIVATE_DEPS simulcap_render opencv_imgproc)

# eval: the metric kernels every report shares (point-to-mesh, chamfer, visibility split,
# MPJPE / PA-MPJPE, per-label IoU).
simulcap_glob(EVAL_SRC eval)
if(EVAL_SRC)
  simulcap_module(simulcap_eval SOURCES ${EVAL_SRC}
    PUBLIC_DEPS simulcap_base simulcap_mesh simulcap_camera simulcap_render Eigen3::Eigen opencv_core
    PRIVATE_DEPS TBB::tbb CGAL::CGAL)
endif()
