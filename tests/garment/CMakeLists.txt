# Garment tests (construction, binding and dressing, the walking scene): every test_*.cpp
# here is its own GoogleTest binary.
simulcap_folder_tests(DEPS simulcap_garment TBB::tbb)
