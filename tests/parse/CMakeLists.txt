# Garment labels (libcore/parse): each test_*.cpp is its own binary.
simulcap_folder_tests(DEPS simulcap_parse simulcap_body simulcap_io opencv_imgproc)
