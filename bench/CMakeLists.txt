add_executable(delta_sim_bench bench_simulation.cpp bench_identify.cpp bench_log.cpp)
target_link_libraries(delta_sim_bench PRIVATE delta_sim benchmark::benchmark delta_warnings)
target_compile_definitions(delta_sim_bench PRIVATE DELTA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
