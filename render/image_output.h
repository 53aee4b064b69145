// Writing frames through OpenImageIO: PNG 8-bit RGBA (sRGB, unassociated alpha) or OpenEXR
// float RGBA (linear, premultiplied). The parts live in render/io/, one concept each:
//   image_encoding.h   pixels as the files take them; the format from the file name
//   pixel_buffer.h     reusable byte storage for encoded frames
//   writer_plugin.h    the OpenImageIO plugin (libdqpose_oiio.so), loaded with dlopen
//   image_file.h       one image file, encoded by the plugin, written through fusion::OutputFile
//   frame_pattern.h    printf-style frame file names
//   frame_writer.h     the writer queue of a sequence (background threads)
// This header includes them all.
#pragma once

#include "render/io/frame_pattern.h"
#include "render/io/frame_writer.h"
#include "render/io/image_encoding.h"
#include "render/io/image_file.h"
#include "render/io/pixel_buffer.h"
#include "render/io/writer_plugin.h"
