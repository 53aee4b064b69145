# dqpose_io: pose and IMU log readers, the TUM writer, calibration files (yaml-cpp), text scanning
# and the one atomic output writer (dq, Eigen, yaml-cpp, nlohmann-json: no Ceres), so that render and tools can
# read and write files
# without the fitter.
set(DQPOSE_IO_SOURCES
    calibration_file.cpp
    imu_log_read.cpp
    log_checks.cpp
    output_file.cpp
    pose_log_read.cpp
    pose_log_write.cpp
    temp_files.cpp
    text_scan.cpp)
dqpose_check_source_list(*.cpp ${DQPOSE_IO_SOURCES})
list(TRANSFORM DQPOSE_IO_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_library(dqpose_io STATIC ${DQPOSE_IO_SOURCES})
add_library(dqpose::io ALIAS dqpose_io)
find_package(yaml-cpp REQUIRED)
target_link_libraries(dqpose_io PUBLIC dqpose::dq nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp dqpose::warnings dqpose::options)
# Linked into the shared libdqpose_render too.
set_target_properties(dqpose_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
