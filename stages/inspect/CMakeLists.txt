simulcap_stage(inspect SOURCES main.cpp DEPS simulcap_stage simulcap_io simulcap_image)
