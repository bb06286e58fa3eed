simulcap_stage(eval SOURCES main.cpp DEPS simulcap_stage simulcap_io simulcap_eval simulcap_body simulcap_scene)
