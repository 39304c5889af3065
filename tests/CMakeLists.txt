include(GoogleTest)

# One executable per suite; each test file proves facts about one part.
function(segsweep_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE segsweep_sweep segsweep_engine GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
endfunction()

add_subdirectory(engine)
add_subdirectory(sweep)
