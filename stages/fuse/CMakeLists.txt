simulcap_stage(fuse SOURCES main.cpp
  DEPS simulcap_stage simulcap_io simulcap_scene simulcap_body simulcap_volume simulcap_render simulcap_image simulcap_parse)
