segsweep_test(spec_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_spec.cpp)
