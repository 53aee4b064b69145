// The tile integrator (pbrt-v4's ImageTileIntegrator): one 16 x 16 tile of a frame, sample by
// sample, in steps —
//   1. camera rays of the sample for every pixel, one coherent stream (rtcIntersect1M);
//   without shadows, AO or ghosts ("unstaged"): 2'. each hit shaded straight into the image;
//   otherwise: 2. hits resolved through ghosts and compacted (most rays meet nothing),
//   3. shadow rays towards the key light and 4. ambient-occlusion rays, as streams
//   (rtcOccluded1M), 5. shading;
//   with spp > 1 the samples accumulate and 6. their mean is stored.
// Every step is a pure function of (world, frame, pixel, sample): tiles render in any order
// on any thread with the same result.
#pragma once

#include <cstddef>

#include "render/frame_setup.h"
#include "render/renderer.h"
#include "render/world_scene.h"

namespace dqpose::render {

inline constexpr int kTileSize = 16;

/// What a tile counts, for FrameStats.
struct TileCounts {
  std::size_t covered = 0;    ///< pixels with alpha > 0
  std::size_t secondary = 0;  ///< shadow, AO and look-through-ghost rays
};

/// Renders tile `tile` (row-major over tiles_x tiles a row) of the frame into `out` (sized for
/// the camera); flushes denormals on this thread while it runs.
TileCounts renderTile(const WorldScene& world, const FrameState& frame, int tile, int tiles_x,
                      Image& out);

}  // namespace dqpose::render
