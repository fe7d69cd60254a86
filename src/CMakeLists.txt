configure_file(delta/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/delta/version.hpp @ONLY)

# The JSON Schemas, compiled in (one source of truth: schemas/ is what the program validates against).
foreach(schema config summary identify-report sweep)
  set(schema_file ${PROJECT_SOURCE_DIR}/schemas/${schema}.schema.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${schema_file})
  string(TOUPPER ${schema} schema_variable)
  string(REPLACE "-" "_" schema_variable ${schema_variable})
  file(READ ${schema_file} DELTA_${schema_variable}_SCHEMA)
endforeach()
configure_file(delta/generated_schemas.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/generated_schemas.hpp @ONLY)

add_library(delta_sim STATIC
  delta/config.cpp
  delta/controller.cpp
  delta/crc32.cpp
  delta/csv.cpp
  delta/escape.cpp
  delta/excite.cpp
  delta/dynamics.cpp
  delta/geometry.cpp
  delta/gnuplot.cpp
  delta/identification_data.cpp
  delta/identify.cpp
  delta/identify_command.cpp
  delta/input_files.cpp
  delta/interrupt.cpp
  delta/threads.cpp
  delta/json_reader.cpp
  delta/kinematics.cpp
  delta/linear_fit.cpp
  delta/mujoco_model.cpp
  delta/output_files.cpp
  delta/plant.cpp
  delta/plant_kernel.cpp
  delta/plant_stepper.cpp
  delta/plot_command.cpp
  delta/plot_identify.cpp
  delta/plot_run.cpp
  delta/plot_sweep.cpp
  delta/plot_workspace.cpp
  delta/regressor.cpp
  delta/row_spool.cpp
  delta/robust_covariance.cpp
  delta/streaming_least_squares.cpp
  delta/run.cpp
  delta/savitzky_golay.cpp
  delta/shortest_double.cpp
  delta/schemas.cpp
  delta/simulation.cpp
  delta/sweep.cpp
  delta/sweep_command.cpp
  delta/trajectory.cpp
  delta/workspace.cpp
  delta/haptics.cpp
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
  target_sources(delta_sim PRIVATE delta/mujoco_plant.cpp)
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
