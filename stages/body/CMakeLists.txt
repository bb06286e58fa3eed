simulcap_stage(body SOURCES main.cpp DEPS simulcap_stage simulcap_body simulcap_cloth simulcap_io simulcap_render)
