simulcap_stage(preview SOURCES main.cpp DEPS simulcap_stage simulcap_io simulcap_render simulcap_volume)
