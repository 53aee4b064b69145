#include "render/tile_integrator.h"

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "render/camera_ray.h"
#include "render/embree_device.h"
#include "render/sampler.h"
#include "render/surface_hit.h"

namespace dqpose::render {
namespace {

using Vec3f = Eigen::Vector3f;

/// Stores one RGBA pixel of the output (built in registers: no store-forwarding stall).
/// Streaming stores were measured too: no gain at 640x480, plus an sfence stall per tile.
inline void storePixel(float* dst, float r, float g, float b, float a) {
#if defined(__SSE__) || defined(__x86_64__)
  _mm_storeu_ps(dst, _mm_setr_ps(r, g, b, a));
#else
  dst[0] = r;
  dst[1] = g;
  dst[2] = b;
  dst[3] = a;
#endif
}

inline void storePixel(float* dst, const Eigen::Vector4f& v) {
  storePixel(dst, v.x(), v.y(), v.z(), v.w());
}

/// Per-thread scratch memory, reused from tile to tile.
struct TileScratch {
  std::vector<RTCRayHit> rays;
  std::vector<SampleHit> hits;  // compact: only rays that met something
  std::vector<int> slot;        // per ray: index into hits, or -1 (nothing there)
  std::vector<RTCRay> occlusion;
  std::vector<int> owner;
  std::vector<Eigen::Vector4f> accum;
};

/// This thread's scratch. Not inlined on purpose: in a shared library every use of a
/// thread_local is a __tls_get_addr call, and inlined GCC repeated it per pixel in renderTile
/// (callgrind: 313k calls a 640x480 frame); through a call the address is taken once a tile.
[[gnu::noinline]] TileScratch& tileScratch() {
  thread_local TileScratch scratch;
  return scratch;
}

/// A shadow or AO ray from just above the hit (offset along the geometric normal); it sees
/// only the body (kMaskBody).
void occlusionRay(RTCRay& ray, const SampleHit& h, const Vec3f& dir, float tfar) {
  const Vec3f o = h.position + h.eps * h.ng;
  ray.org_x = o.x();
  ray.org_y = o.y();
  ray.org_z = o.z();
  ray.tnear = 0.0f;
  ray.dir_x = dir.x();
  ray.dir_y = dir.y();
  ray.dir_z = dir.z();
  ray.time = h.time;
  ray.tfar = tfar;
  ray.mask = WorldScene::kMaskBody;
  ray.id = 0;
  ray.flags = 0;
}

/// One tile of one frame: its pixel rectangle, its scratch and counters, and the steps.
class TileRun {
 public:
  TileRun(const WorldScene& world, const FrameState& frame, int tile, int tiles_x, Image& out)
      : world_(world),
        frame_(frame),
        shading_(world.settings.shading),
        scratch_(tileScratch()),
        out_(out),
        image_width_(world.settings.camera.width),
        x0_((tile % tiles_x) * kTileSize),
        y0_((tile / tiles_x) * kTileSize),
        w_(std::min(kTileSize, world.settings.camera.width - x0_)),
        h_(std::min(kTileSize, world.settings.camera.height - y0_)),
        n_(w_ * h_),
        spp_(world.settings.spp) {
    scratch_.rays.resize(static_cast<std::size_t>(n_));
    scratch_.hits.resize(static_cast<std::size_t>(n_));
    scratch_.slot.resize(static_cast<std::size_t>(n_));
    if (spp_ > 1) scratch_.accum.assign(static_cast<std::size_t>(n_), Eigen::Vector4f::Zero());
    rtcInitIntersectContext(&coherent_);
    coherent_.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcInitIntersectContext(&incoherent_);
  }

  TileCounts run() {
    const bool staged =
        shading_.shadows || shading_.ao_samples > 0 || !world_.ghost_instances.empty();
    for (int s = 0; s < spp_; ++s) {
      const auto sample = static_cast<std::uint32_t>(s);
      traceCameraRays(sample);
      if (!staged) {
        shadeUnstaged();
        continue;
      }
      const int hit_count = compactHits();
      if (shading_.shadows) traceShadows(hit_count);
      if (shading_.ao_samples > 0) traceAmbientOcclusion(hit_count, sample);
      shadeStaged();
    }
    if (spp_ > 1) storeMean();
    return counts_;
  }

 private:
  float* row(int jj) const {
    return &out_.rgba[4 *
                      (static_cast<std::size_t>(y0_ + jj) * static_cast<std::size_t>(image_width_) +
                       static_cast<std::size_t>(x0_))];
  }

  /// A sample's value into the image (spp 1) or the tile's accumulator.
  void deposit(float* px, int q, const Eigen::Vector4f& v) {
    if (spp_ == 1) {
      storePixel(px, v);
      counts_.covered += v.w() > 0 ? 1 : 0;
    } else {
      scratch_.accum[static_cast<std::size_t>(q)] += v;
    }
  }

  /// 1. Camera rays of `sample` for every pixel of the tile, traced as one coherent stream.
  void traceCameraRays(std::uint32_t sample) {
    const auto spp = static_cast<std::uint32_t>(spp_);
    for (int jj = 0, q = 0; jj < h_; ++jj) {
      const int j = y0_ + jj;
      for (int ii = 0; ii < w_; ++ii, ++q) {
        const int i = x0_ + ii;
        const auto pixel = static_cast<std::uint32_t>(j * image_width_ + i);
        float ox = 0.5f;
        float oy = 0.5f;
        if (spp_ > 1) {
          const Eigen::Vector2f o = sampling::cmj(
              sample, spp, sampling::patternSeed(frame_.seed, pixel, sampling::kPixelPosition));
          ox = o.x();
          oy = o.y();
        }
        const float time =
            world_.blur ? sampling::stratified1D(
                              sample, spp,
                              sampling::patternSeed(frame_.seed, pixel, sampling::kShutterTime))
                        : 0.0f;
        Vec3f dir = frame_.basis.direction(static_cast<float>(i) + ox, static_cast<float>(j) + oy);
        dir *= 1.0f / std::sqrt(dir.squaredNorm());
        setCameraRay(scratch_.rays[static_cast<std::size_t>(q)], frame_.basis.origin, dir, time,
                     static_cast<unsigned>(q));
      }
    }
    rtcIntersect1M(world_.trace_scene, &coherent_, scratch_.rays.data(), static_cast<unsigned>(n_),
                   sizeof(RTCRayHit));
  }

  /// 2'. Without secondary rays or ghosts: each hit shaded at once, straight into the output.
  void shadeUnstaged() {
    for (int jj = 0, q = 0; jj < h_; ++jj) {
      float* px = row(jj);
      for (int ii = 0; ii < w_; ++ii, ++q, px += 4) {
        const RTCRayHit& r = scratch_.rays[static_cast<std::size_t>(q)];
        if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
          if (spp_ == 1) storePixel(px, 0.0f, 0.0f, 0.0f, 0.0f);
          continue;
        }
        SampleHit h;
        h.dir = Vec3f(r.ray.dir_x, r.ray.dir_y, r.ray.dir_z);
        h.time = r.ray.time;
        surfaceAt<false>(world_, frame_, r, world_.roleOf(r.hit.instID[0]), h);
        const Vec3f rgb = shade(shading_, h, 1.0f);
        deposit(px, q, Eigen::Vector4f(rgb.x(), rgb.y(), rgb.z(), 1.0f));
      }
    }
  }

  /// 2. Surfaces (looking through ghosts), kept compactly: most rays meet nothing. Returns the
  /// number of hits; slot[q] is ray q's index among them, or -1.
  int compactHits() {
    int hit_count = 0;
    for (int q = 0; q < n_; ++q) {
      const RTCRayHit& r = scratch_.rays[static_cast<std::size_t>(q)];
      int& slot = scratch_.slot[static_cast<std::size_t>(q)];
      slot = -1;
      if (r.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      SampleHit& h = scratch_.hits[static_cast<std::size_t>(hit_count)];
      h.dir = Vec3f(r.ray.dir_x, r.ray.dir_y, r.ray.dir_z);
      h.time = r.ray.time;
      h.ray = q;
      counts_.secondary += static_cast<std::size_t>(resolveHit(world_, frame_, r, h, incoherent_));
      if (h.kind == HitKind::kMiss && h.transmit == 1.0f) continue;
      slot = hit_count++;
    }
    return hit_count;
  }

  /// 3. Shadow rays towards the key light from every lit surface.
  void traceShadows(int hit_count) {
    scratch_.occlusion.resize(static_cast<std::size_t>(n_));
    scratch_.owner.resize(static_cast<std::size_t>(n_));
    unsigned count = 0;
    for (int k = 0; k < hit_count; ++k) {
      const SampleHit& h = scratch_.hits[static_cast<std::size_t>(k)];
      if (h.kind == HitKind::kMiss || h.key_cos <= 0) continue;
      occlusionRay(scratch_.occlusion[count], h, frame_.key_trace,
                   std::numeric_limits<float>::infinity());
      scratch_.owner[count++] = k;
    }
    if (count > 0)
      rtcOccluded1M(world_.trace_scene, &incoherent_, scratch_.occlusion.data(), count,
                    sizeof(RTCRay));
    counts_.secondary += count;
    for (unsigned c = 0; c < count; ++c) {
      if (scratch_.occlusion[c].tfar < 0)
        scratch_.hits[static_cast<std::size_t>(scratch_.owner[c])].visible = 0.0f;
    }
  }

  /// 4. Ambient occlusion: cosine-weighted rays of length ao_radius from every surface.
  void traceAmbientOcclusion(int hit_count, std::uint32_t sample) {
    const int ao_n = shading_.ao_samples;
    scratch_.occlusion.resize(static_cast<std::size_t>(n_) * static_cast<std::size_t>(ao_n));
    scratch_.owner.resize(static_cast<std::size_t>(n_));
    unsigned count = 0;
    int hits = 0;
    for (int k = 0; k < hit_count; ++k) {
      const SampleHit& h = scratch_.hits[static_cast<std::size_t>(k)];
      if (h.kind == HitKind::kMiss) continue;
      const auto pixel =
          static_cast<std::uint32_t>((y0_ + h.ray / w_) * image_width_ + x0_ + h.ray % w_);
      const std::uint32_t seed = sampling::hashCombine(
          sampling::patternSeed(frame_.seed, pixel, sampling::kAmbientOcclusion), sample);
      Vec3f b1, b2;
      orthonormalBasis(h.ng, b1, b2);
      for (int a = 0; a < ao_n; ++a) {
        const Vec3f d = sampling::cosineHemisphere(
            sampling::cmj(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(ao_n), seed));
        occlusionRay(scratch_.occlusion[count++], h, d.x() * b1 + d.y() * b2 + d.z() * h.ng,
                     world_.ao_radius);
      }
      scratch_.owner[static_cast<std::size_t>(hits++)] = k;
    }
    if (count > 0)
      rtcOccluded1M(world_.trace_scene, &incoherent_, scratch_.occlusion.data(), count,
                    sizeof(RTCRay));
    counts_.secondary += count;
    for (int k = 0; k < hits; ++k) {
      int open = 0;
      for (int a = 0; a < ao_n; ++a) {
        open += scratch_.occlusion[static_cast<std::size_t>(k * ao_n + a)].tfar >= 0 ? 1 : 0;
      }
      scratch_.hits[static_cast<std::size_t>(scratch_.owner[static_cast<std::size_t>(k)])].ao_open =
          static_cast<float>(open) / static_cast<float>(ao_n);
    }
  }

  /// 5. Shading of the compacted hits: the ghosts' colour in front, plus the surface behind
  /// them weighted by their transmittance.
  void shadeStaged() {
    for (int jj = 0, q = 0; jj < h_; ++jj) {
      float* px = row(jj);
      for (int ii = 0; ii < w_; ++ii, ++q, px += 4) {
        const int slot = scratch_.slot[static_cast<std::size_t>(q)];
        Eigen::Vector4f v = Eigen::Vector4f::Zero();
        if (slot >= 0) {
          const SampleHit& h = scratch_.hits[static_cast<std::size_t>(slot)];
          v = Eigen::Vector4f(h.ghost_rgb.x(), h.ghost_rgb.y(), h.ghost_rgb.z(), 1.0f - h.transmit);
          if (h.kind != HitKind::kMiss) {
            v.head<3>() += shade(shading_, h, h.transmit);
            v.w() = 1.0f;
          }
        }
        deposit(px, q, v);
      }
    }
  }

  /// 6. With spp > 1: the mean of the accumulated samples into the image.
  void storeMean() {
    const float inv_spp = 1.0f / static_cast<float>(spp_);
    for (int jj = 0, q = 0; jj < h_; ++jj) {
      float* px = row(jj);
      for (int ii = 0; ii < w_; ++ii, ++q, px += 4) {
        const Eigen::Vector4f v = scratch_.accum[static_cast<std::size_t>(q)] * inv_spp;
        storePixel(px, v);
        counts_.covered += v.w() > 0 ? 1 : 0;
      }
    }
  }

  const WorldScene& world_;
  const FrameState& frame_;
  const ShadingOptions& shading_;
  TileScratch& scratch_;
  Image& out_;
  const int image_width_;
  const int x0_, y0_, w_, h_, n_;
  const int spp_;
  RTCIntersectContext coherent_;
  RTCIntersectContext incoherent_;
  TileCounts counts_;
};

}  // namespace

TileCounts renderTile(const WorldScene& world, const FrameState& frame, int tile, int tiles_x,
                      Image& out) {
  ScopedFlushDenormals flush_denormals;
  return TileRun(world, frame, tile, tiles_x, out).run();
}

}  // namespace dqpose::render
