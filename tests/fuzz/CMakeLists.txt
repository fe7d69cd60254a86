# libFuzzer harnesses (clang): the config loader with --set overrides, the CSV readers, the
# log writer's number formatting and CRC-32, the gnuplot and MJCF writers, and recording maps with their recordings.
foreach(harness fuzz_config fuzz_csv fuzz_numbers fuzz_writers fuzz_recording)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE delta_sim delta_warnings)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
