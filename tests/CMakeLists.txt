add_executable(delta_sim_tests
  allocation_test.cpp
  bad_input_test.cpp
  cli_test.cpp
  output_test.cpp
  identify_test.cpp
  dynamics_test.cpp
  kinematics_test.cpp
  schema_test.cpp
  trajectory_test.cpp
  simulation_test.cpp
  sweep_test.cpp
)
target_link_libraries(delta_sim_tests PRIVATE delta_sim GTest::gtest_main delta_warnings)
target_compile_definitions(delta_sim_tests PRIVATE
  DELTA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DELTA_SIM_EXE="$<TARGET_FILE:delta-sim>")
add_dependencies(delta_sim_tests delta-sim)
include(GoogleTest)
gtest_discover_tests(delta_sim_tests DISCOVERY_TIMEOUT 60)
