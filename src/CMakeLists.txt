configure_file(delta/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/delta/version.hpp @ONLY)

add_library(delta_sim STATIC
  delta/config.cpp
  delta/controller.cpp
  delta/csv.cpp
  delta/dynamics.cpp
  delta/geometry.cpp
  delta/identification_data.cpp
  delta/identify.cpp
  delta/identify_command.cpp
  delta/json_reader.cpp
  delta/kinematics.cpp
  delta/linear_fit.cpp
  delta/plant.cpp
  delta/regressor.cpp
  delta/run.cpp
  delta/savitzky_golay.cpp
  delta/simulation.cpp
  delta/trajectory.cpp
)
target_include_directories(delta_sim PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_features(delta_sim PUBLIC cxx_std_20)
target_link_libraries(delta_sim
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Boost::headers Ceres::ceres delta_warnings)
