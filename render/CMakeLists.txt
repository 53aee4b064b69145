# render: CPU offline renderer on Embree 3, meshes via assimp, images via OpenImageIO, legend
# text via FreeType.
#
# OpenImageIO is reached only through the module libdqpose_oiio.so (render/oiio_plugin),
# loaded with dlopen on first use: Debian's OpenImageIO drags in ~260 shared libraries that
# cost any process linking it ~0.3 s at start-up (see render/io/image_writer_plugin.h).
# The library is shared so that the plugin can be found next to it wherever it is installed
# (io/writer_plugin.cpp asks dladdr where the library is; cmake/DqposeInstall.cmake).
# By stage, as pbrt-v4: the world built once, the frame set up, the tile integrator; io/ writes
# the files. Listed explicitly (a GLOB would silently miss files in new sub-folders).
set(DQPOSE_RENDER_SOURCES
    # the body and the scene's parts
    mesh_loader.cpp point_cloud.cpp scene.cpp curve_geometry.cpp trajectory_overlay.cpp ground_plane.cpp
    embree_device.cpp camera.cpp camera_framing.cpp motion_blur.cpp instance_pose.cpp
    # the renderer's stages
    world_scene.cpp frame_setup.cpp tile_integrator.cpp renderer.cpp
    # images: 2D marks, files, video, whole runs
    image_annotation.cpp sphere_view.cpp
    io/image_encoding.cpp io/pixel_buffer.cpp io/writer_plugin.cpp io/image_file.cpp io/frame_pattern.cpp
    io/frame_writer.cpp video_output.cpp sequence.cpp library_versions.cpp)
dqpose_check_source_list(*.cpp ${DQPOSE_RENDER_SOURCES})
dqpose_check_source_list(io/*.cpp ${DQPOSE_RENDER_SOURCES})
list(TRANSFORM DQPOSE_RENDER_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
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
