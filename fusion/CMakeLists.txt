# dqpose_fusion: evaluation metrics, resampling and the continuous-time fitter (dq + Ceres); the
# log readers and writers are the target dqpose_io in io/. Every source is listed (no file(GLOB):
# a glob of this folder would silently drop the subfolders' files). Which headers are public API
# and which are internal: fusion/README.md.
add_subdirectory(io)

# eval/: association, Umeyama alignment, pose errors.
set(DQPOSE_EVAL_SOURCES
    eval/eval.cpp
    eval/pose_errors.cpp)
# interp/: the `dqpose interp` glue (pose logs <-> dq::PoseInterpolator) and the query time grid.
set(DQPOSE_INTERP_SOURCES
    interp/interp.cpp
    interp/time_grid.cpp)
# fit/: the public fit.h (fitTrajectory, sampleTrajectory), set-up and initial guess, report,
# span, weight selection.
set(DQPOSE_FIT_SOURCES
    fit/fit_init.cpp
    fit/fit_problem.cpp
    fit/fit_report.cpp
    fit/fit_sanity.cpp
    fit/fit_span.cpp
    fit/fit_weight_selection.cpp)
# fit/core/: the fit driver over an abstract trajectory model, compiled once (not per order).
set(DQPOSE_FIT_CORE_SOURCES
    fit/core/fit_build.cpp
    fit/core/fit_core.cpp
    fit/core/fit_reestimate.cpp
    fit/core/fit_solve.cpp
    fit/core/fit_statistics.cpp
    fit/core/fit_weights.cpp)
# fit/model/: the split and coupled fitters (one translation unit per spline order), their
# residuals, manifold, gravity and bias model.
set(DQPOSE_FIT_MODEL_SOURCES
    fit/model/fit_problem_k3.cpp
    fit/model/fit_problem_k4.cpp
    fit/model/fit_problem_k5.cpp
    fit/model/fit_problem_k6.cpp
    fit/model/fit_problem_dq_k3.cpp
    fit/model/fit_problem_dq_k4.cpp
    fit/model/fit_problem_dq_k5.cpp
    fit/model/fit_problem_dq_k6.cpp
    fit/model/imu_gate.cpp)
# fit/solver/: the envelope Levenberg-Marquardt, stacked costs, Jacobian writer, noise estimation.
set(DQPOSE_FIT_SOLVER_SOURCES
    fit/solver/banded_solver.cpp
    fit/solver/noise_estimation.cpp)
# calib/: the self-calibration initializer (time offset, extrinsic, gravity from nothing).
set(DQPOSE_CALIB_SOURCES
    calib/grid_least_squares.cpp
    calib/fuse_calibration.cpp
    calib/initializer.cpp
    calib/kernel_smoother.cpp
    calib/lever_arm_gravity.cpp
    calib/pose_outliers.cpp
    calib/rate_samples.cpp
    calib/rotation_alignment.cpp
    calib/sensor_units.cpp
    calib/time_offset_search.cpp)
set(DQPOSE_FUSION_SOURCES ${DQPOSE_EVAL_SOURCES} ${DQPOSE_INTERP_SOURCES} ${DQPOSE_FIT_SOURCES}
    ${DQPOSE_FIT_CORE_SOURCES} ${DQPOSE_FIT_MODEL_SOURCES} ${DQPOSE_FIT_SOLVER_SOURCES} ${DQPOSE_CALIB_SOURCES})
foreach(_dir . eval interp fit fit/core fit/model fit/solver calib)
  dqpose_check_source_list(${_dir}/*.cpp ${DQPOSE_FUSION_SOURCES})
endforeach()
list(TRANSFORM DQPOSE_FUSION_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_library(dqpose_fusion STATIC ${DQPOSE_FUSION_SOURCES})
add_library(dqpose::fusion ALIAS dqpose_fusion)
target_link_libraries(dqpose_fusion PUBLIC dqpose::dq dqpose::io Ceres::ceres nlohmann_json::nlohmann_json
                      PRIVATE dqpose::warnings dqpose::options)
