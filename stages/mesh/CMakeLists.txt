simulcap_stage(mesh SOURCES main.cpp DEPS simulcap_stage simulcap_io simulcap_mesh simulcap_volume simulcap_render)
