if(TARGET simulcap_volume)
  simulcap_test(test_volume_io SOURCES test_vdb_io.cpp DEPS simulcap_volume)
endif()
