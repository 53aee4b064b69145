# Command-line tests run the real dqpose binary (dqpose_test::dqposeBinary()) as a child process.
dqpose_add_test_suite(cli
  SOURCES
    test_cli_common.cpp
    test_cli_docs.cpp
    test_cli_eval.cpp
    test_cli_fuse.cpp
    test_cli_fuse_calibration.cpp
    test_cli_fuse_sanity.cpp
    test_cli_help.cpp
    test_cli_interp.cpp
    test_cli_outputs.cpp
    test_cli_parse.cpp
    test_cli_plot.cpp
    test_cli_render.cpp
  LIBS dqpose::fusion dqpose::plot dqpose::cli_parse)
add_dependencies(cli_tests dqpose)

# The shared contract check (../shared/contract_check.py), when that folder exists.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/../shared/contract_check.py)
  add_test(NAME cli.contract_check
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../shared/contract_check.py $<TARGET_FILE:dqpose>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.contract_check PROPERTIES LABELS cli TIMEOUT 600)
endif()
