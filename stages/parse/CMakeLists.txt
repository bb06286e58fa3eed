simulcap_stage(parse SOURCES main.cpp
  DEPS simulcap_stage simulcap_io simulcap_scene simulcap_track simulcap_body simulcap_parse simulcap_image)
