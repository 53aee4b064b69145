# render: CPU offline renderer on Embree 3, meshes via assimp, images via OpenImageIO, legend
# text via FreeType.
#
# OpenImageIO is reached only through the module libdqpose_oiio.so (render/oiio_plugin),
# loaded with dlopen on first use: Debian's OpenImageIO drags in ~260 shared libraries that
# cost any process linking it ~0.3 s at start-up (see render/image_writer_plugin.h).
# The library is shared so that the plugin can be found next to it wherever it is installed
# (image_output.cpp asks dladdr where the library is; cmake/DqposeInstall.cmake).
file(GLOB DQPOSE_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dqpose_render SHARED ${DQPOSE_RENDER_SOURCES})
add_library(dqpose::render ALIAS dqpose_render)
target_link_libraries(dqpose_render PUBLIC dqpose::dq dqpose::io embree
                      PRIVATE assimp::assimp Freetype::Freetype TBB::tbb ${CMAKE_DL_LIBS} dqpose::warnings dqpose::options)

add_library(dqpose_render_oiio MODULE ${CMAKE_CURRENT_SOURCE_DIR}/oiio_plugin/oiio_writer.cpp)
target_include_directories(dqpose_render_oiio PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(dqpose_render_oiio PRIVATE OpenImageIO::OpenImageIO dqpose::warnings dqpose::options)
set_target_properties(dqpose_render_oiio PROPERTIES OUTPUT_NAME dqpose_oiio
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin
                      CXX_VISIBILITY_PRESET hidden)
add_dependencies(dqpose_render dqpose_render_oiio)
