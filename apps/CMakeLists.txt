# main is the wiring; each subcommand is a file of its own (its options and the call into the library).
add_executable(delta-sim
  delta_sim_main.cpp
  cli.cpp
  excite_subcommand.cpp
  export_mjcf_subcommand.cpp
  identify_subcommand.cpp
  plot_subcommand.cpp
  run_subcommand.cpp
  sweep_subcommand.cpp
  transparency_subcommand.cpp
  validate_subcommand.cpp
  workspace_subcommand.cpp)
target_link_libraries(delta-sim PRIVATE delta_sim CLI11::CLI11 delta_warnings)

# The man page, from the program's own --help (scripts/make_manpage.sh, Debian: help2man).
find_program(DELTA_HELP2MAN help2man)
set(delta_manpage ${CMAKE_CURRENT_BINARY_DIR}/delta-sim.1)
if(DELTA_HELP2MAN)
  add_custom_command(OUTPUT ${delta_manpage}
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/make_manpage.sh $<TARGET_FILE:delta-sim> ${delta_manpage}
            ${CMAKE_INSTALL_FULL_DATADIR}/delta-sim ${CMAKE_INSTALL_FULL_DOCDIR}
    DEPENDS delta-sim ${PROJECT_SOURCE_DIR}/scripts/make_manpage.sh
    COMMENT "Writing the man page delta-sim.1 (help2man)")
  add_custom_target(delta-sim-manpage ALL DEPENDS ${delta_manpage})
else()
  message(STATUS "delta-sim: help2man not found (Debian: help2man): no man page")
  add_custom_target(delta-sim-manpage)
endif()

# `cmake --install build/release [--prefix P]`: the program, its man page and bash completion, the
# schemas it validates against and the documentation (the library: src/CMakeLists.txt).
install(TARGETS delta-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(DELTA_HELP2MAN)
  install(FILES ${delta_manpage} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()
install(FILES delta-sim-completion.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME delta-sim)
# The shipped configs and examples sit beside the schemas they name ("$schema": "../schemas/...",
# a sweep's "base": "../data/paper.json"), so they run from there as they do in the repository.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/delta-sim/schemas)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/delta-sim/data)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/delta-sim/examples
        USE_SOURCE_PERMISSIONS)
# The README and docs/ keep their relative layout, so the README's links work where installed.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/CITATION.cff
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
