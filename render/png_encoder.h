// PNG encoding in memory with libpng (Debian's libpng16), for the frames of `dqpose render`.
//
// Why not OpenImageIO's PNG writer (which is libpng too): reaching it means loading
// OpenImageIO and its ~260 shared libraries, ~0.3 s of one core per process, which was 22 % of
// the CPU time of a 60-frame 640x480 render (perf). libpng alone binds two libraries (libpng,
// zlib). EXR still goes through OpenImageIO (render/image_writer_plugin.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace render {

/// 8-bit RGBA, colour type 6, unassociated alpha, rows top first, tightly packed; an sRGB chunk
/// (perceptual intent, with the gAMA and cHRM libpng writes with it). `level` is zlib's (0..9),
/// no row filter (adaptive filtering doubles the time for ~2x smaller files). The encoded file
/// replaces `out` (its storage is reused). Throws RenderError naming `path` when libpng fails.
void encodePng(const std::string& path, const std::uint8_t* rgba, int width, int height, int level,
               std::vector<unsigned char>& out);

}  // namespace render
