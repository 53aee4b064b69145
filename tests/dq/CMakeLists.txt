# Ceres is used only for ceres::Jet instantiations of the dq templates.
dqpose_add_test_suite(dq Ceres::ceres)
