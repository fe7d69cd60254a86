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
  delta/csv.cpp
  delta/dynamics.cpp
  delta/geometry.cpp
  delta/gnuplot.cpp
  delta/identification_data.cpp
  delta/identify.cpp
  delta/identify_command.cpp
  delta/input_files.cpp
  delta/interrupt.cpp
  delta/json_reader.cpp
  delta/kinematics.cpp
  delta/linear_fit.cpp
  delta/mujoco_model.cpp
  delta/output_files.cpp
  delta/plant.cpp
  delta/plant_stepper.cpp
  delta/plot_command.cpp
  delta/plot_identify.cpp
  delta/plot_run.cpp
  delta/plot_sweep.cpp
  delta/regressor.cpp
  delta/run.cpp
  delta/savitzky_golay.cpp
  delta/schemas.cpp
  delta/simulation.cpp
  delta/sweep.cpp
  delta/sweep_command.cpp
  delta/trajectory.cpp
)
target_include_directories(delta_sim PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_features(delta_sim PUBLIC cxx_std_20)
target_link_libraries(delta_sim
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Boost::headers Ceres::ceres ZLIB::ZLIB Threads::Threads delta_warnings)


# The MuJoCo plant, when MuJoCo is there (Debian libmujoco-dev); everything else builds without it.
if(DELTA_MUJOCO_FOUND)
  target_sources(delta_sim PRIVATE delta/mujoco_plant.cpp)
  target_compile_definitions(delta_sim PUBLIC DELTA_HAVE_MUJOCO)
  target_include_directories(delta_sim PRIVATE ${DELTA_MUJOCO_INCLUDE_DIR})
  target_link_libraries(delta_sim PRIVATE ${DELTA_MUJOCO_LIBRARY})
endif()
