# Command-line tests run the real dqpose binary (dqpose_test::dqposeBinary()) as a child process.
set(_dir ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB _src CONFIGURE_DEPENDS ${_dir}/*.cpp)
if(_src)
  add_executable(cli_tests ${_src})
  add_dependencies(cli_tests dqpose)
  target_link_libraries(cli_tests PRIVATE dqpose::test_support GTest::gtest_main dqpose::fusion dqpose::plot dqpose::warnings dqpose::options)
  gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
endif()

# The shared contract check (../shared/contract_check.py), when that folder exists.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/../shared/contract_check.py)
  add_test(NAME cli.contract_check
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/../shared/contract_check.py $<TARGET_FILE:dqpose>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.contract_check PROPERTIES LABELS cli TIMEOUT 600)
endif()
