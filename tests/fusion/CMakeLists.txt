dqpose_add_test_suite(fusion dqpose::fusion)
