# tools: the dqpose command line. One file per subcommand; main only parses and delegates.
# dqpose_cli_parse: the parsing of command-line values (tools/cli_parse.h), a library of its own
# so that cli_tests and the fuzz target fuzz_cli_numbers test the code dqpose runs.
add_library(dqpose_cli_parse STATIC ${CMAKE_CURRENT_SOURCE_DIR}/cli_parse.cpp)
add_library(dqpose::cli_parse ALIAS dqpose_cli_parse)
target_include_directories(dqpose_cli_parse PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dqpose_cli_parse PUBLIC CLI11::CLI11 PRIVATE dqpose::io dqpose::warnings dqpose::options)

set(DQPOSE_TOOL_SOURCES
    cli_options.cpp
    cmd_eval.cpp
    cmd_fuse.cpp
    cmd_interp.cpp
    cmd_plot.cpp
    cmd_render.cpp
    main.cpp
    version.cpp)
dqpose_check_source_list(*.cpp cli_parse.cpp ${DQPOSE_TOOL_SOURCES})
list(TRANSFORM DQPOSE_TOOL_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_executable(dqpose ${DQPOSE_TOOL_SOURCES})
target_include_directories(dqpose PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(dqpose PRIVATE dqpose::cli_parse dqpose::fusion dqpose::render CLI11::CLI11 dqpose::warnings
                      dqpose::options)
