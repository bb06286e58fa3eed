# Synthetic RGBD generator tests.
simulcap_test(test_synth_render SOURCES test_synth_render.cpp DEPS simulcap_datasets)
