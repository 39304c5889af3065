# Everything of sweep/ but the command line's entry point is one library, so
# that tests link what the CLI runs.
file(GLOB sweep_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM sweep_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(segsweep_sweep ${sweep_sources})
target_compile_definitions(segsweep_sweep PRIVATE SEGSWEEP_VERSION="${PROJECT_VERSION}"
                           SEGSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(segsweep_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(segsweep_sweep PUBLIC segsweep_engine nlohmann_json::nlohmann_json CLI11::CLI11
                      ${HDF5_C_LIBRARIES})

add_executable(segsweep main.cpp)
target_link_libraries(segsweep PRIVATE segsweep_sweep)
set_target_properties(segsweep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
