add_executable(delta-sim delta_sim_main.cpp)
target_link_libraries(delta-sim PRIVATE delta_sim CLI11::CLI11 delta_warnings)
