configure_file(delta/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/delta/version.hpp @ONLY)

# The JSON Schemas, compiled in (one source of truth: schemas/ is what the program validates against).
foreach(schema config summary identify-report sweep recording)
  set(schema_file ${PROJECT_SOURCE_DIR}/schemas/${schema}.schema.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${schema_file})
  string(TOUPPER ${schema} schema_variable)
  string(REPLACE "-" "_" schema_variable ${schema_variable})
  file(READ ${schema_file} DELTA_${schema_variable}_SCHEMA)
endforeach()
configure_file(delta/generated_schemas.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/generated_schemas.hpp @ONLY)

add_library(delta_sim STATIC
  # Unity batches of 8 in this order: kept as it was before the folders (another order makes GCC 12
  # see a false use-after-free inside Eigen); src/delta/README.md lists the files by folder.
  delta/commands/config.cpp
  delta/sim/controller.cpp
  delta/io/crc32.cpp
  delta/io/csv.cpp
  delta/io/escape.cpp
  delta/design/excite.cpp
  delta/model/dynamics.cpp
  delta/model/geometry.cpp
  delta/plot/gnuplot.cpp
  delta/identify/identification_data.cpp
  delta/identify/identify.cpp
  delta/commands/identify_command.cpp
  delta/io/input_files.cpp
  delta/io/interrupt.cpp
  delta/io/threads.cpp
  delta/io/json_reader.cpp
  delta/model/kinematics.cpp
  delta/identify/linear_fit.cpp
  delta/mujoco/mujoco_model.cpp
  delta/io/output_files.cpp
  delta/sim/plant.cpp
  delta/sim/plant_kernel.cpp
  delta/loop/plant_stepper.cpp
  delta/plot/plot_command.cpp
  delta/plot/plot_identify.cpp
  delta/plot/plot_run.cpp
  delta/plot/plot_sweep.cpp
  delta/plot/plot_workspace.cpp
  delta/plot/plot_transparency.cpp
  delta/model/regressor.cpp
  delta/identify/row_spool.cpp
  delta/identify/robust_covariance.cpp
  delta/identify/streaming_least_squares.cpp
  delta/commands/run.cpp
  delta/identify/savitzky_golay.cpp
  delta/io/shortest_double.cpp
  delta/io/schemas.cpp
  delta/loop/simulation.cpp
  delta/commands/sweep.cpp
  delta/commands/sweep_command.cpp
  delta/sim/trajectory.cpp
  delta/design/workspace.cpp
  delta/design/transparency.cpp
  delta/sim/haptics.cpp
  delta/io/json_text.cpp
  delta/number_text.cpp
  delta/commands/plausibility.cpp
  delta/identify/recording.cpp
  delta/sim/transmission.cpp
)
add_library(delta_sim::delta_sim ALIAS delta_sim)
# No FMA contraction: the hot functions have an AVX2 clone beside the baseline one
# (delta/cpu_dispatch.hpp), and both must round alike.
target_compile_options(delta_sim PRIVATE -ffp-contract=off)
target_include_directories(delta_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(delta_sim PUBLIC cxx_std_20)
# The public headers need Eigen and nlohmann_json only; the rest is private (a static library's
# consumers still link it: the package config finds it again, see cmake/delta_simConfig.cmake.in).
target_link_libraries(delta_sim
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Boost::headers Ceres::ceres NLopt::nlopt ZLIB::ZLIB Threads::Threads $<BUILD_INTERFACE:delta_warnings>)


# The MuJoCo plant, when MuJoCo is there (Debian libmujoco-dev); everything else builds without it.
if(DELTA_MUJOCO_FOUND)
  target_sources(delta_sim PRIVATE delta/mujoco/mujoco_plant.cpp)
  target_compile_definitions(delta_sim PUBLIC DELTA_HAVE_MUJOCO)
  target_include_directories(delta_sim PRIVATE ${DELTA_MUJOCO_INCLUDE_DIR})
  target_link_libraries(delta_sim PRIVATE ${DELTA_MUJOCO_LIBRARY})
endif()

# `cmake --install`: the library, its headers (src/delta/*.hpp and the generated version.hpp) and a
# package config, so that another project can find_package(delta_sim) and link delta_sim::delta_sim.
install(TARGETS delta_sim EXPORT delta_sim_targets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY delta/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/delta FILES_MATCHING PATTERN "*.hpp")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/delta/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/delta)
set(delta_config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/delta_sim)
install(EXPORT delta_sim_targets NAMESPACE delta_sim:: FILE delta_simTargets.cmake DESTINATION ${delta_config_dir})
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/delta_simConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/delta_simConfig.cmake INSTALL_DESTINATION ${delta_config_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/delta_simConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/delta_simConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/delta_simConfigVersion.cmake
        DESTINATION ${delta_config_dir})
