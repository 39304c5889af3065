# End-to-end tests of the sweep runner: the segsweep CLI run as a child process.
segsweep_test(runner_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_runner_guard.cpp ${CMAKE_CURRENT_SOURCE_DIR}/test_runner.cpp ${CMAKE_CURRENT_SOURCE_DIR}/test_runner_resume.cpp ${CMAKE_CURRENT_SOURCE_DIR}/test_bench.cpp)
target_compile_definitions(runner_tests PRIVATE SEGSWEEP_BINARY="$<TARGET_FILE:segsweep>")
add_dependencies(runner_tests segsweep)
