add_executable(delta-sim delta_sim_main.cpp)
target_link_libraries(delta-sim PRIVATE delta_sim CLI11::CLI11 delta_warnings)

# `cmake --install build/release [--prefix P]`: the program, the schemas it validates against, and
# the documentation (the library, its headers and a package config are not installed yet).
include(GNUInstallDirs)
install(TARGETS delta-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/delta-sim/schemas)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
