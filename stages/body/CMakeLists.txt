simulcap_stage(body SOURCES main.cpp DEPS simulcap_stage simulcap_body simulcap_garment simulcap_io simulcap_render)
