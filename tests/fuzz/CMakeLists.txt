# libFuzzer harnesses (clang): the config loader with --set overrides, the CSV readers, and the
# log writer's number formatting and CRC-32.
foreach(harness fuzz_config fuzz_csv fuzz_numbers)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE delta_sim delta_warnings)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
