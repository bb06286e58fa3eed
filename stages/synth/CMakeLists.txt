simulcap_stage(synth SOURCES main.cpp DEPS simulcap_stage simulcap_io simulcap_datasets simulcap_body)
