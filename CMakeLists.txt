cmake_minimum_required(VERSION 3.22)  # Ubuntu 22.04; presets file version 3 (CMake 3.21)
project(delta-sim VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Closed-loop simulation and identification of a cable-driven modified delta manipulator")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DELTA_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DELTA_BUILD_BENCHMARKS "Build the Google Benchmark programs (if the library is found)" ON)
option(DELTA_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(DELTA_BUILD_FUZZERS "Build the libFuzzer harnesses in tests/fuzz (needs clang; see the fuzz preset)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)            # header-only: Boost.Odeint
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres 2.1 REQUIRED)             # identify: bounded least squares, covariance
find_package(NLopt 2.7 REQUIRED)             # excite: COBYLA, derivative-free with constraints
option(DELTA_WITH_MUJOCO "Build the MuJoCo plant if MuJoCo is found" ON)
set(DELTA_MUJOCO_FOUND OFF)
if(DELTA_WITH_MUJOCO)
  # Not find_package(mujoco): Debian 12's mujocoConfig.cmake names include folders of packages
  # it does not depend on (libqhull_r), which CMake then rejects. The header and library suffice.
  find_path(DELTA_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
  find_library(DELTA_MUJOCO_LIBRARY mujoco)
  if(DELTA_MUJOCO_INCLUDE_DIR AND DELTA_MUJOCO_LIBRARY)
    set(DELTA_MUJOCO_FOUND ON)
    message(STATUS "delta-sim: MuJoCo found (${DELTA_MUJOCO_LIBRARY}): plant.model = \"mujoco\" and its tests are built")
  else()
    message(STATUS "delta-sim: MuJoCo not found (Debian: libmujoco-dev): no mujoco plant, its tests skipped")
  endif()
else()
  message(STATUS "delta-sim: DELTA_WITH_MUJOCO=OFF: no mujoco plant")
endif()
find_package(Threads REQUIRED)               # sweep: worker threads
find_package(ZLIB REQUIRED)                  # CRC-32 of logs (summary.json records it)

# Warnings per target, as STYLE.md asks.
add_library(delta_warnings INTERFACE)
target_compile_options(delta_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${DELTA_WARNINGS_AS_ERRORS}>:-Werror>
  # GCC 12 reports false -Wrestrict on std::string concatenation ("." + name + "..."), GCC PR 105329.
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

include(GNUInstallDirs)   # install destinations (bin, lib, include, share/...)
add_subdirectory(src)
add_subdirectory(apps)

if(DELTA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(DELTA_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DELTA_BUILD_FUZZERS needs clang (libFuzzer): use the fuzz preset")
  endif()
  add_subdirectory(tests/fuzz)
endif()

if(DELTA_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    message(STATUS "delta-sim: Google Benchmark found, building bench/")
    add_subdirectory(bench)
  else()
    message(STATUS "delta-sim: Google Benchmark not found, benchmarks skipped")
  endif()
endif()
