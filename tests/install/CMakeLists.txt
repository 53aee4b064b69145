# install.consumer: `cmake --install` of this build into a scratch prefix, then a consumer
# project (consumer/) built against it with find_package(dqpose) from the README's example
# programs, which are run; the installed dqpose must find its image writer in the prefix.
add_test(NAME install.consumer
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_test
                 -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                 -DCOMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer_test.cmake)
set_tests_properties(install.consumer PROPERTIES LABELS install TIMEOUT 900)
