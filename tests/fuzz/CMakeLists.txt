# libFuzzer harnesses (clang): the config loader with --set overrides, and the CSV readers.
foreach(harness fuzz_config fuzz_csv)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE delta_sim delta_warnings)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
