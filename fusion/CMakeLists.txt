# fusion: evaluation metrics, resampling and the continuous-time fitter (dq + Ceres); the log
# readers and writers are the target dqpose_io in io/.
add_subdirectory(io)
file(GLOB DQPOSE_FUSION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dqpose_fusion STATIC ${DQPOSE_FUSION_SOURCES})
add_library(dqpose::fusion ALIAS dqpose_fusion)
target_link_libraries(dqpose_fusion PUBLIC dqpose::dq dqpose::io Ceres::ceres nlohmann_json::nlohmann_json
                      PRIVATE dqpose::warnings dqpose::options)
# The self-calibration initializer (fusion/calib: time offset, extrinsic, gravity from nothing).
set(DQPOSE_CALIB_SOURCES
    grid_least_squares.cpp
    fuse_calibration.cpp
    initializer.cpp
    kernel_smoother.cpp
    lever_arm_gravity.cpp
    pose_outliers.cpp
    rate_samples.cpp
    rotation_alignment.cpp
    sensor_units.cpp
    time_offset_search.cpp)
list(TRANSFORM DQPOSE_CALIB_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/calib/)
target_sources(dqpose_fusion PRIVATE ${DQPOSE_CALIB_SOURCES})
