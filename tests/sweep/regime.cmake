segsweep_test(regime_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_regime.cpp)
