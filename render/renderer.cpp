// The Renderer ties the stages together: the world built once (world_scene.h), each frame set
// up (frame_setup.h), then its tiles rendered in parallel (tile_integrator.h).
#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <utility>

#include "render/frame_setup.h"
#include "render/tile_integrator.h"
#include "render/world_scene.h"

namespace dqpose::render {

struct Renderer::Impl {
  WorldScene world;
  FrameState frame;
  std::unique_ptr<tbb::task_arena> arena;
  std::unique_ptr<tbb::task_arena> arena_minus_one;  // one thread fewer (nullptr with one thread)
  bool reserve_core = false;
};

Renderer::Renderer(BodyModel body, PoseSampler sampler, Timeline timeline, RenderSettings settings)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  WorldScene& w = d.world;
  w.settings = std::move(settings);
  w.timeline = timeline;
  w.sampler = std::move(sampler);
  w.settings.camera.validate();
  w.validate();
  w.blur = w.settings.shutter > 0;
  w.device = std::make_unique<EmbreeDevice>(w.settings.device_config);
  // More threads than cores only oversubscribes (and makes TBB warn); pixels never depend on it.
  const int threads = std::min(w.settings.threads, tbb::info::default_concurrency());
  d.arena = threads > 0 ? std::make_unique<tbb::task_arena>(threads)
                        : std::make_unique<tbb::task_arena>();
  const int concurrency = threads > 0 ? threads : tbb::info::default_concurrency();
  if (concurrency > 1) d.arena_minus_one = std::make_unique<tbb::task_arena>(concurrency - 1);
  d.arena->execute([&] { w.build(std::move(body)); });
}

Renderer::~Renderer() = default;

std::int64_t Renderer::frameCount() const { return impl_->world.timeline.frameCount(); }
const Timeline& Renderer::timeline() const { return impl_->world.timeline; }
const RenderSettings& Renderer::settings() const { return impl_->world.settings; }
double Renderer::bodyRadius() const { return impl_->world.body->radius(); }

void Renderer::renderFrame(std::int64_t k, Image& out, FrameStats* stats) {
  Impl& d = *impl_;
  const PinholeCamera& cam = d.world.settings.camera;
  out.width = cam.width;
  out.height = cam.height;
  out.rgba.resize(4 * static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height));
  const int tiles_x = (cam.width + kTileSize - 1) / kTileSize;
  const int tiles_y = (cam.height + kTileSize - 1) / kTileSize;
  std::atomic<std::size_t> covered{0};
  std::atomic<std::size_t> secondary{0};
  tbb::task_arena& arena = d.reserve_core && d.arena_minus_one ? *d.arena_minus_one : *d.arena;
  arena.execute([&] {
    setUpFrame(d.world, k, d.frame);
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 1),
                      [&](const tbb::blocked_range<int>& range) {
                        for (int tile = range.begin(); tile != range.end(); ++tile) {
                          const TileCounts counts =
                              renderTile(d.world, d.frame, tile, tiles_x, out);
                          covered.fetch_add(counts.covered, std::memory_order_relaxed);
                          secondary.fetch_add(counts.secondary, std::memory_order_relaxed);
                        }
                      });
  });
  d.world.device->check("rendering frame " + std::to_string(k));
  if (stats) {
    stats->frame = k;
    stats->time_s = d.frame.time_s;
    stats->motion_keys = d.frame.motion_keys;
    stats->covered_pixels = covered.load();
    stats->primary_rays = static_cast<std::size_t>(cam.width) *
                          static_cast<std::size_t>(cam.height) *
                          static_cast<std::size_t>(d.world.settings.spp);
    stats->secondary_rays = secondary.load();
  }
}

void Renderer::reserveCore(bool reserve) { impl_->reserve_core = reserve; }

Image Renderer::renderFrame(std::int64_t k, FrameStats* stats) {
  Image out;
  renderFrame(k, out, stats);
  return out;
}

}  // namespace dqpose::render
