# Cloth simulator tests: every test_*.cpp here is its own GoogleTest binary.
simulcap_folder_tests(DEPS simulcap_cloth TBB::tbb)
