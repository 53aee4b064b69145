include(GoogleTest)

# Shared test helpers (central differences, quaternion matchers, paths to fixtures). The
# absolute paths go into test_paths.cpp alone (tests/support/test_paths.h), so that the other
# test objects do not depend on where the checkout is.
add_library(dqpose_test_paths STATIC ${PROJECT_SOURCE_DIR}/tests/support/test_paths.cpp)
target_include_directories(dqpose_test_paths PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(dqpose_test_paths PRIVATE
  DQPOSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DQPOSE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  DQPOSE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  DQPOSE_BINARY="$<TARGET_FILE:dqpose>")

add_library(dqpose_test_support INTERFACE)
add_library(dqpose::test_support ALIAS dqpose_test_support)
target_include_directories(dqpose_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(dqpose_test_support INTERFACE dqpose_test_paths dqpose::dq GTest::gtest GTest::gmock)


add_subdirectory(dq)
add_subdirectory(io)
add_subdirectory(fusion)
add_subdirectory(render)
add_subdirectory(cli)
add_subdirectory(plot)
add_subdirectory(install)
add_subdirectory(docs)
add_subdirectory(cluster)
add_subdirectory(bench)
