# The world frame, the floor and the person mask (libcore/scene). test_scene_synth runs on
# the shared tiny sequence (a ctest fixture); the others are procedural.
simulcap_test(test_world_frame SOURCES test_world_frame.cpp DEPS simulcap_scene)
simulcap_test(test_floor_person SOURCES test_floor_person.cpp DEPS simulcap_scene)
simulcap_test(test_scene_synth SOURCES test_scene_synth.cpp FIXTURE synth-tiny
              DEPS simulcap_scene simulcap_io nlohmann_json::nlohmann_json)
add_dependencies(test_scene_synth simulcap-synth)
