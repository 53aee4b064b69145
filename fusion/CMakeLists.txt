# fusion: pose/IMU log I/O, evaluation metrics and the continuous-time fitter (dq + Ceres).
file(GLOB DQPOSE_FUSION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dqpose_fusion STATIC ${DQPOSE_FUSION_SOURCES})
add_library(dqpose::fusion ALIAS dqpose_fusion)
target_link_libraries(dqpose_fusion PUBLIC dqpose::dq Ceres::ceres nlohmann_json::nlohmann_json
                      PRIVATE dqpose::warnings dqpose::options)
# Calibration initializers (fusion/calib) and the calibration file I/O (fusion/io/calibration_file,
# yaml-cpp): built into this target for now; fusion/io becomes its own target (dqpose::io).
find_package(yaml-cpp REQUIRED)
file(GLOB DQPOSE_CALIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/calib/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
target_sources(dqpose_fusion PRIVATE ${DQPOSE_CALIB_SOURCES})
target_link_libraries(dqpose_fusion PRIVATE yaml-cpp)
