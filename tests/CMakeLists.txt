add_executable(delta_sim_tests
  allocation_test.cpp
  conventions_test.cpp
  coverage_test.cpp
  bad_input_test.cpp
  cli_test.cpp
  output_test.cpp
  plot_test.cpp
  plot_publication_test.cpp
  security_test.cpp
  integrity_test.cpp
  hardening_test.cpp
  log_format_test.cpp
  newcomer_test.cpp
  identify_test.cpp
  identify_doubt_test.cpp
  recording_test.cpp
  transmission_test.cpp
  impedance_test.cpp
  transparency_test.cpp
  passivity_test.cpp
  dynamics_test.cpp
  excite_test.cpp
  kinematics_test.cpp
  schema_test.cpp
  trajectory_test.cpp
  workspace_test.cpp
  haptics_test.cpp
  simulation_test.cpp
  shortest_double_test.cpp
  sweep_test.cpp
  threads_test.cpp
)
target_link_libraries(delta_sim_tests PRIVATE delta_sim GTest::gtest_main delta_warnings)
if(DELTA_MUJOCO_FOUND)
  target_sources(delta_sim_tests PRIVATE mujoco_test.cpp)
  target_include_directories(delta_sim_tests PRIVATE ${DELTA_MUJOCO_INCLUDE_DIR})
  target_link_libraries(delta_sim_tests PRIVATE ${DELTA_MUJOCO_LIBRARY})
endif()
target_compile_definitions(delta_sim_tests PRIVATE
  DELTA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DELTA_SIM_EXE="$<TARGET_FILE:delta-sim>")
# The tests run the program: building them builds it. A dependency of the link step on the
# program's file, not add_dependencies, so that Ninja compiles the tests while the library and
# the program are still compiling (add_dependencies makes every test source wait for them).
set_property(TARGET delta_sim_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:delta-sim>)
include(GoogleTest)
gtest_discover_tests(delta_sim_tests DISCOVERY_TIMEOUT 60)

# The example scripts (examples/) run for real: a shell loop and GNU parallel (local and
# --sshlogin :), and a Slurm job array on a single-node Slurm started for the test (needs root,
# slurm-wlm, munge: skipped, exit 77, without them).
add_test(NAME Examples.ShellLoopAndGnuParallel
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/test_examples.sh $<TARGET_FILE:delta-sim>)
add_test(NAME Examples.SlurmJobArrayAndMerge
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/test_slurm.sh $<TARGET_FILE:delta-sim>)
set_tests_properties(Examples.ShellLoopAndGnuParallel Examples.SlurmJobArrayAndMerge PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 180)
add_test(NAME Repository.ExplainsItself COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/test_self_contained.sh)
set_tests_properties(Repository.ExplainsItself PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME Install.ProgramLibraryAndPackageConfig COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/test_install.sh ${PROJECT_BINARY_DIR})
add_test(NAME Install.BashCompletionMatchesTheHelp
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/test_completion.sh $<TARGET_FILE:delta-sim>)
