simulcap_stage(oracle SOURCES main.cpp DEPS simulcap_stage simulcap_io simulcap_body simulcap_scene simulcap_track)
