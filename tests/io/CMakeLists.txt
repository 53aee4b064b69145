# io_tests: the log readers and writers and the output-file writer; links dqpose::io alone (no
# Ceres), which keeps that target honest about its dependencies.
dqpose_add_test_suite(io dqpose::io)
