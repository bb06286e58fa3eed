# End-to-end tests of the stage executables: they run build/bin/simulcap-<stage> on data
# written in the test, so each test target builds after the executables it runs.
simulcap_test(test_inspect_cli SOURCES test_inspect_cli.cpp DEPS opencv_core opencv_imgcodecs)
add_dependencies(test_inspect_cli simulcap-inspect)

simulcap_test(test_convert_tum_cli SOURCES test_convert_tum_cli.cpp DEPS opencv_core opencv_imgcodecs)
add_dependencies(test_convert_tum_cli simulcap-convert-tum simulcap-inspect)

simulcap_test(test_stage_framework_cli SOURCES test_stage_framework_cli.cpp
              DEPS opencv_core nlohmann_json::nlohmann_json)
add_dependencies(test_stage_framework_cli simulcap-testscene simulcap-inspect simulcap-convert-tum)

simulcap_test(test_preview_cli SOURCES test_preview_cli.cpp DEPS simulcap_io simulcap_volume opencv_imgcodecs)
add_dependencies(test_preview_cli simulcap-preview)

simulcap_test(test_body_cli SOURCES test_body_cli.cpp DEPS simulcap_io simulcap_body nlohmann_json::nlohmann_json opencv_imgcodecs)
target_compile_definitions(test_body_cli PRIVATE
  SIMULCAP_CMU_DIR="${PROJECT_SOURCE_DIR}/datasets/body/cmu")
add_dependencies(test_body_cli simulcap-body)

simulcap_test(test_synth_cli SOURCES test_synth_cli.cpp
              DEPS simulcap_io simulcap_eval simulcap_garment simulcap_render opencv_imgcodecs)
target_compile_definitions(test_synth_cli PRIVATE
  SIMULCAP_CMU_DIR="${PROJECT_SOURCE_DIR}/datasets/body/cmu")
add_dependencies(test_synth_cli simulcap-synth simulcap-inspect)

# The shared synthetic sequences (fixtures of tests/CMakeLists.txt), checked against their
# own ground truth.
simulcap_test(test_synth_tiny SOURCES test_synth_tiny.cpp FIXTURE synth-tiny
              DEPS simulcap_io simulcap_eval simulcap_garment simulcap_render opencv_imgcodecs)
add_dependencies(test_synth_tiny simulcap-synth simulcap-inspect)
simulcap_test(test_synth_short SOURCES test_synth_short.cpp FIXTURE synth-short
              DEPS simulcap_io simulcap_body)
add_dependencies(test_synth_short simulcap-synth)

simulcap_test(test_track_body_cli SOURCES test_track_body_cli.cpp FIXTURE synth-tiny
              DEPS simulcap_io simulcap_body simulcap_scene)
add_dependencies(test_track_body_cli simulcap-track-body simulcap-synth)

simulcap_test(test_eval_oracle_cli SOURCES test_eval_oracle_cli.cpp FIXTURE synth-tiny
              DEPS simulcap_io nlohmann_json::nlohmann_json)
add_dependencies(test_eval_oracle_cli simulcap-eval simulcap-oracle simulcap-testscene simulcap-synth)

simulcap_test(test_parse_cli SOURCES test_parse_cli.cpp FIXTURE synth-tiny
              DEPS simulcap_io nlohmann_json::nlohmann_json opencv_imgcodecs)
add_dependencies(test_parse_cli simulcap-parse simulcap-eval simulcap-oracle simulcap-synth simulcap-testscene)

simulcap_test(test_fuse_cli SOURCES test_fuse_cli.cpp FIXTURE synth-tiny
              DEPS simulcap_io nlohmann_json::nlohmann_json opencv_imgcodecs)
add_dependencies(test_fuse_cli simulcap-fuse simulcap-oracle simulcap-synth simulcap-body)

simulcap_test(test_mesh_cli SOURCES test_mesh_cli.cpp FIXTURE synth-tiny
              DEPS simulcap_io simulcap_mesh simulcap_volume nlohmann_json::nlohmann_json)
add_dependencies(test_mesh_cli simulcap-mesh simulcap-eval simulcap-oracle simulcap-synth)
