segsweep_test(jobfile_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_jobfile.cpp)
