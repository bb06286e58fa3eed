simulcap_test(test_base SOURCES test_files_json.cpp test_config.cpp test_command_line.cpp
              test_stage_output.cpp
              DEPS simulcap_base simulcap_stage)
