simulcap_stage(testscene SOURCES main.cpp DEPS simulcap_stage simulcap_io simulcap_datasets)
