# Snapshots (ParaView frames) and the plotting tools, run on real output.
segsweep_test(snapshot_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_snapshots.cpp)
target_compile_definitions(snapshot_tests PRIVATE SEGSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# tools/plot.py and tools/render_snapshots.py on a tiny sweep run by the CLI itself.
segsweep_test(snapshot_tool_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_snapshots_tools.cpp)
target_compile_definitions(snapshot_tool_tests PRIVATE SEGSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           SEGSWEEP_CLI="$<TARGET_FILE:segsweep>")
add_dependencies(snapshot_tool_tests segsweep)
