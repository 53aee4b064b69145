# Command-line tests run the real dqpose binary (dqpose_test::dqposeBinary()) as a child process.
dqpose_add_test_suite(cli dqpose::fusion dqpose::plot dqpose::cli_parse)
add_dependencies(cli_tests dqpose)

# The shared contract check (../shared/contract_check.py), when that folder exists.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/../shared/contract_check.py)
  add_test(NAME cli.contract_check
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../shared/contract_check.py $<TARGET_FILE:dqpose>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.contract_check PROPERTIES LABELS cli TIMEOUT 600)
endif()
