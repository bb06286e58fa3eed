simulcap_test(test_artifact_io SOURCES test_artifact_io.cpp DEPS simulcap_io)
simulcap_test(test_sequence SOURCES test_sequence.cpp DEPS simulcap_io simulcap_image)
simulcap_test(test_glb_skin SOURCES test_glb_skin.cpp DEPS simulcap_io)
