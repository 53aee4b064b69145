# `cmake --install BUILD --prefix P`: headers, libraries, the dqpose program, the OpenImageIO
# writer plugin and a CMake package, so that another project can write
#
#   find_package(dqpose 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE dqpose::fusion dqpose::render)
#
# Layout under P (GNUInstallDirs):
#   include/{dq,fusion,render}/...h          headers, included as <dq/sclerp.h> ...
#   lib/libdqpose_render.so                  the renderer (shared: it finds its plugin next to itself)
#   lib/libdqpose_{io,fusion,plot}.a         the other libraries (static)
#   lib/dqpose/libdqpose_oiio.so             the image writer plugin (render/io/image_writer_plugin.h)
#   lib/cmake/dqpose/                        dqposeConfig.cmake, ...Version.cmake, ...Targets.cmake
#   bin/dqpose                               the command line (RUNPATH $ORIGIN/../lib)
# The plugin is found at run time relative to libdqpose_render.so or the running program
# (render/io/writer_plugin.cpp), never through the build tree; DQPOSE_OIIO_PLUGIN overrides.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The libraries of the package, each exported as dqpose::<name without "dqpose_">. Adding a
# library (as fusion/io's dqpose_io was) is one entry here; its headers come with their folder.
set(DQPOSE_EXPORTED_LIBRARIES dqpose_dq dqpose_io dqpose_fusion dqpose_render dqpose_plot)
# Folders whose headers are installed (every *.h below them, sub-folders included).
set(DQPOSE_INSTALLED_HEADER_DIRS dq fusion render)

# The helper INTERFACE targets (warning flags, options) are link-only dependencies of the static
# libraries, so they are exported too (as dqpose::warnings, dqpose::options); they put no
# compile flags on a consumer.
foreach(_target IN LISTS DQPOSE_EXPORTED_LIBRARIES ITEMS dqpose_warnings dqpose_options)
  string(REGEX REPLACE "^dqpose_" "" _name ${_target})
  set_target_properties(${_target} PROPERTIES EXPORT_NAME ${_name})
endforeach()
target_include_directories(dqpose_dq INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# Where the plugin is, relative to the installed library and program (io/writer_plugin.cpp).
set(DQPOSE_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/dqpose)
file(RELATIVE_PATH _dqpose_plugin_from_bin /${CMAKE_INSTALL_BINDIR} /${DQPOSE_PLUGIN_INSTALL_DIR})
file(RELATIVE_PATH _dqpose_plugin_from_lib /${CMAKE_INSTALL_LIBDIR} /${DQPOSE_PLUGIN_INSTALL_DIR})
set_source_files_properties(${PROJECT_SOURCE_DIR}/render/io/writer_plugin.cpp TARGET_DIRECTORY dqpose_render
  PROPERTIES COMPILE_DEFINITIONS "DQPOSE_PLUGIN_FROM_BINDIR=\"${_dqpose_plugin_from_bin}\";DQPOSE_PLUGIN_FROM_LIBDIR=\"${_dqpose_plugin_from_lib}\"")
file(RELATIVE_PATH _dqpose_lib_from_bin /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
set_target_properties(dqpose PROPERTIES INSTALL_RPATH "$ORIGIN/${_dqpose_lib_from_bin}")

install(TARGETS ${DQPOSE_EXPORTED_LIBRARIES} dqpose_warnings dqpose_options
        EXPORT dqposeTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS dqpose RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS dqpose_render_oiio LIBRARY DESTINATION ${DQPOSE_PLUGIN_INSTALL_DIR})
foreach(_dir IN LISTS DQPOSE_INSTALLED_HEADER_DIRS)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_dir} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.h" PATTERN "oiio_plugin" EXCLUDE)
endforeach()

set(DQPOSE_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dqpose)
install(EXPORT dqposeTargets NAMESPACE dqpose:: DESTINATION ${DQPOSE_CMAKE_INSTALL_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/dqposeConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/dqposeConfig.cmake
                              INSTALL_DESTINATION ${DQPOSE_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dqposeConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dqposeConfig.cmake ${PROJECT_BINARY_DIR}/dqposeConfigVersion.cmake
        DESTINATION ${DQPOSE_CMAKE_INSTALL_DIR})
