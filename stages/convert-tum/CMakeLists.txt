simulcap_stage(convert-tum SOURCES main.cpp DEPS simulcap_stage simulcap_io)
