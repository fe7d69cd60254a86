# A project outside delta-sim that uses its installed library (scripts/test_install.sh builds it
# against `cmake --install` output: -DCMAKE_PREFIX_PATH=PREFIX).
cmake_minimum_required(VERSION 3.22)
project(delta_sim_consumer LANGUAGES CXX)
find_package(delta_sim 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE delta_sim::delta_sim)
