# io_tests: the log readers and writers and the output-file writer; links dqpose::io alone (no
# Ceres), which keeps that target honest about its dependencies.
dqpose_add_test_suite(io
  SOURCES
    test_imu_log_io.cpp
    test_imu_log_physical.cpp
    test_output_file.cpp
    test_pose_log_io.cpp
  LIBS dqpose::io)
