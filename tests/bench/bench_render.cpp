// Render speed: ms per 640x480 frame and Mrays/s at spp 1, with and without shadows, for spot
// (5,856 triangles) and the Stanford bunny (69,666, glmark2-data), against a bare Embree loop
// in the same run that casts the same primary rays (same device config, same ray generation,
// 16x16 tiles over TBB, rtcIntersect1M coherent streams, no instance, no shading, no output).
// End to end: the whole `dqpose render` process writing a 60-frame PNG sequence, against a bare
// loop over the same 60 frames (the body moved by an instance transform each frame).
// The machine is shared: every comparison is interleaved (bare, then ours, in each iteration)
// and the best time of each side is kept, wall time and CPU time (all threads of the process;
// for the child process user + system from wait4) separately: on a loaded machine the CPU
// times are the steadier measure of the work done, the wall times what a user waits.
//
//   build/bin/bench_render [--benchmark_filter=Frame]
//
// After the runs a summary table prints the times and the ratios the issue asks for:
//   render / bare                 (target <= 1.5 at spp 1 without shadows, encoding excluded)
//   end-to-end fps                (issue 11 item 6: >= 150 for 60 frames, PNG written)
//   end-to-end / bare 60 frames   (issue 11 item 6: <= 1.6)
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/camera_ray.h"
#include "render/embree_device.h"
#include "render/image_output.h"
#include "render/mesh_loader.h"
#include "render/renderer.h"
#include "render/sequence.h"
#include "support/test_paths.h"

using namespace dqpose;

extern char** environ;

namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr int kSequenceFrames = 60;
constexpr double kFps = 30.0;

const std::string kSpot = test::sourceDir() + "/tests/data/meshes/spot.obj";
const std::string kBunny = "/usr/share/glmark2/models/bunny.obj";

std::string meshPath(int which) { return which == 0 ? kSpot : kBunny; }
const char* meshName(int which) { return which == 0 ? "spot" : "bunny"; }

/// The camera of every benchmark: 40 degrees vertical field of view, looking at the origin.
render::PinholeCamera benchCamera() {
  render::PinholeCamera c;
  c.width = kWidth;
  c.height = kHeight;
  render::setVerticalFieldOfView(c, 40.0);
  c.world_p_camera = Eigen::Vector3d(0.0, 0.4, 3.4);
  c.world_R_camera =
      render::lookAtRotation(c.world_p_camera, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  return c;
}

/// world_T_body(t): a slow circle in the x-z plane while turning about y.
render::Pose poseAt(double t) {
  render::Pose p;
  p.position =
      Eigen::Vector3d(0.25 * std::sin(t), 0.05 * std::sin(2 * t), 0.25 * std::cos(t) - 0.25);
  p.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.8 * t, Eigen::Vector3d::UnitY()));
  return p;
}

const render::TriangleMesh& mesh(int which) {
  static std::map<int, render::TriangleMesh> cache;
  auto it = cache.find(which);
  if (it == cache.end()) it = cache.emplace(which, render::loadMesh(meshPath(which))).first;
  return it->second;
}

bool available(int which, benchmark::State& state) {
  if (std::filesystem::exists(meshPath(which))) return true;
  state.SkipWithError((meshPath(which) + " not installed").c_str());
  return false;
}

// ---------------------------------------------------------------------------------------------
// The bare Embree loop: the same camera rays, nothing else.

struct BareScene {
  render::EmbreeDevice device;
  render::EmbreeScene mesh_scene;
  render::EmbreeScene world;  // one instance of mesh_scene (for moving frames)
  render::EmbreeGeometry instance;

  explicit BareScene(const render::TriangleMesh& m)
      : mesh_scene(render::newScene(device)), world(render::newScene(device)) {
    render::EmbreeGeometry g = render::newGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          m.positions.size()));
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), m.triangles.size()));
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      for (int k = 0; k < 3; ++k) v[3 * i + static_cast<std::size_t>(k)] = m.positions[i][k];
    }
    for (std::size_t i = 0; i < m.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k)
        idx[3 * i + static_cast<std::size_t>(k)] = m.triangles[i][static_cast<std::size_t>(k)];
    }
    rtcCommitGeometry(g.get());
    rtcAttachGeometry(mesh_scene.get(), g.get());
    rtcCommitScene(mesh_scene.get());
    instance = render::newGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(instance.get(), mesh_scene.get());
    place(0.0);
    rtcAttachGeometry(world.get(), instance.get());
    rtcCommitScene(world.get());
    device.check("bare scene");
  }

  void place(double t) {
    const render::Pose p = poseAt(t);
    const Eigen::Matrix3d r = p.rotation.toRotationMatrix();
    float m[12];
    for (int c = 0; c < 3; ++c) {
      for (int row = 0; row < 3; ++row) m[3 * c + row] = static_cast<float>(r(row, c));
    }
    for (int row = 0; row < 3; ++row) m[9 + row] = static_cast<float>(p.position[row]);
    rtcSetGeometryTransform(instance.get(), 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m);
    rtcCommitGeometry(instance.get());
  }
};

/// Casts one ray through every pixel centre of `cam` at `scene`; returns the hit count.
std::size_t bareFrame(RTCScene scene, const render::PinholeCamera& cam) {
  constexpr int kTile = 16;
  const int tiles_x = (cam.width + kTile - 1) / kTile;
  const int tiles_y = (cam.height + kTile - 1) / kTile;
  const render::CameraRayBasis basis = cam.rayBasis();
  const Eigen::Vector3f org = basis.origin;
  std::atomic<std::size_t> hits{0};
  tbb::parallel_for(
      tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](const tbb::blocked_range<int>& range) {
        render::ScopedFlushDenormals ftz;
        RTCRayHit rays[kTile * kTile];
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        for (int tile = range.begin(); tile != range.end(); ++tile) {
          const int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
          const int w = std::min(kTile, cam.width - x0), h = std::min(kTile, cam.height - y0);
          const int n = w * h;
          for (int q = 0; q < n; ++q) {
            const float u = static_cast<float>(x0 + q % w) + 0.5f,
                        v = static_cast<float>(y0 + q / w) + 0.5f;
            Eigen::Vector3f d = basis.direction(u, v);
            d *= 1.0f / std::sqrt(d.squaredNorm());
            render::setCameraRay(rays[q], org, d, 0.0f, static_cast<unsigned>(q));
          }
          rtcIntersect1M(scene, &ctx, rays, static_cast<unsigned>(n), sizeof(RTCRayHit));
          std::size_t local = 0;
          for (int q = 0; q < n; ++q)
            local += rays[q].hit.geomID != RTC_INVALID_GEOMETRY_ID ? 1 : 0;
          hits.fetch_add(local, std::memory_order_relaxed);
        }
      });
  return hits.load();
}

/// Best (smallest) times of the interleaved measurements, by name, for the summary.
std::map<std::string, double>& results() {
  static std::map<std::string, double> r;
  return r;
}

void keepMin(const std::string& name, double ms) {
  auto [it, fresh] = results().try_emplace(name, ms);
  if (!fresh) it->second = std::min(it->second, ms);
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// CPU time of this process (all threads), ms.
double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// Wall and CPU time of one measured region; the best (smallest) of each is kept.
struct Timer {
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
  double cpu0 = processCpuMs();
  double wallMs() const { return msSince(wall0); }
  double cpuMs() const { return processCpuMs() - cpu0; }
};

void keepBest(double& best_wall, double& best_cpu, double wall, double cpu) {
  best_wall = std::min(best_wall, wall);
  best_cpu = std::min(best_cpu, cpu);
}

/// One 640x480 frame at spp 1: dqpose's renderer (float image out, no encoding) and, in the same
/// iteration, the bare Embree loop over the same primary rays (the mesh directly, no instance).
/// Interleaving keeps both under the same machine load; the best of each is kept. The reported
/// time is the renderer's.
void BM_Frame(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const bool shadows = state.range(1) != 0;
  if (!available(which, state)) return;
  BareScene bare(mesh(which));
  // The renderer's frame 0 puts the body at poseAt(0); the bare loop sees it from the same camera
  // expressed in the mesh frame.
  render::PinholeCamera bare_cam = benchCamera();
  const render::Pose p = poseAt(0.0);
  bare_cam.world_p_camera = p.rotation.conjugate() * (bare_cam.world_p_camera - p.position);
  bare_cam.world_R_camera = p.rotation.conjugate() * bare_cam.world_R_camera;

  render::RenderSettings s;
  s.camera = benchCamera();
  s.shading.shadows = shadows;
  render::Timeline tl;
  tl.end_s = 10.0;
  tl.fps = kFps;
  render::Renderer r(mesh(which), poseAt, tl, s);
  render::Image img;
  render::FrameStats stats;
  r.renderFrame(0, img, &stats);  // warm up both
  std::size_t hits = bareFrame(bare.mesh_scene.get(), bare_cam);
  double best_bare = 1e30, best_render = 1e30, cpu_bare = 1e30, cpu_render = 1e30;
  for (auto _ : state) {
    Timer bare_timer;
    hits = bareFrame(bare.mesh_scene.get(), bare_cam);
    keepBest(best_bare, cpu_bare, bare_timer.wallMs(), bare_timer.cpuMs());
    Timer render_timer;
    r.renderFrame(0, img, &stats);
    const double render_ms = render_timer.wallMs();
    keepBest(best_render, cpu_render, render_ms, render_timer.cpuMs());
    state.SetIterationTime(render_ms * 1e-3);
    benchmark::DoNotOptimize(img.rgba.data());
  }
  if (hits != stats.covered_pixels)
    state.SkipWithError("renderer and bare loop disagree on the covered pixels");
  const double primary = static_cast<double>(kWidth) * kHeight;
  const double rays = static_cast<double>(stats.primary_rays + stats.secondary_rays);
  state.counters["bare_ms"] = best_bare;
  state.counters["render_ms"] = best_render;
  state.counters["ratio"] = best_render / best_bare;
  state.counters["bare_cpu_ms"] = cpu_bare;
  state.counters["render_cpu_ms"] = cpu_render;
  state.counters["bare_Mrays_s"] = primary * 1e-3 / best_bare;
  state.counters["render_Mrays_s"] = rays * 1e-3 / best_render;
  state.counters["hit_fraction"] = static_cast<double>(hits) / primary;
  const std::string key = std::string(meshName(which)) + (shadows ? "/shadows" : "/plain");
  keepMin(key + "/bare", best_bare);
  keepMin(key + "/render", best_render);
  keepMin(key + "/bare_cpu", cpu_bare);
  keepMin(key + "/render_cpu", cpu_render);
  results()[key + "/rays"] = rays;
}

/// Bare Embree through one instance level (for reference: what tracing in the world frame costs).
void BM_BareEmbreeInstance(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  if (!available(which, state)) return;
  BareScene bare(mesh(which));
  const render::PinholeCamera cam = benchCamera();
  std::size_t hits = 0;
  for (auto _ : state) {
    hits = bareFrame(bare.world.get(), cam);
    benchmark::DoNotOptimize(hits);
  }
  state.counters["Mrays_s"] = benchmark::Counter(static_cast<double>(kWidth) * kHeight * 1e-6,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

/// A scratch folder for the sequences (removed at exit).
const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    std::string templ =
        (std::filesystem::temp_directory_path() / "dqpose-bench-render-XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr) std::abort();
    return std::filesystem::path(templ);
  }();
  return dir;
}

/// The trajectory of poseAt as a TUM file, 100 Hz for 3 s.
std::string trajectoryFile() {
  const std::string path = (scratch() / "traj.tum").string();
  if (!std::filesystem::exists(path)) {
    std::ofstream f(path);
    char line[256];
    for (int i = 0; i <= 300; ++i) {
      const double t = i * 0.01;
      const render::Pose p = poseAt(t);
      std::snprintf(line, sizeof(line), "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t,
                    p.position.x(), p.position.y(), p.position.z(), p.rotation.x(), p.rotation.y(),
                    p.rotation.z(), p.rotation.w());
      f << line;
    }
  }
  return path;
}

std::string dqposeBinary() {
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "dqpose").string();
}

/// Runs the program, waits; returns its exit code (-1 if it did not exit) and its CPU time
/// (user + system, ms) in cpu_ms.
int runProcess(const std::vector<std::string>& args, double& cpu_ms) {
  std::vector<std::string> storage = args;
  std::vector<char*> argv;
  for (std::string& a : storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int err = posix_spawn(&pid, storage[0].c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) return -1;
  int status = 0;
  rusage usage{};
  while (wait4(pid, &status, 0, &usage) < 0) {
  }
  auto ms = [](const timeval& tv) {
    return static_cast<double>(tv.tv_sec) * 1e3 + static_cast<double>(tv.tv_usec) * 1e-3;
  };
  cpu_ms = ms(usage.ru_utime) + ms(usage.ru_stime);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// 60 frames, three ways, interleaved in every iteration (best of each kept):
///  - bare: the bare Embree loop over the same 60 frames (move the instance, commit, cast);
///  - process: the whole `dqpose render` process (start-up, OpenImageIO, log, mesh, render,
///    60 PNG files written);
///  - in-process: render::renderSequence in this process (mesh, render, 60 PNGs written; the
///    image writer is already loaded here).
/// The reported time is the process's.
void BM_Sequence60(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  if (!available(which, state)) return;
  const std::string bin = dqposeBinary();
  if (!std::filesystem::exists(bin)) {
    state.SkipWithError("dqpose binary not built next to bench_render");
    return;
  }
  BareScene bare(mesh(which));
  const render::PinholeCamera cam = benchCamera();
  char intrinsics[128], camera[256];
  std::snprintf(intrinsics, sizeof(intrinsics), "%.9f,%.9f,%.9f,%.9f", cam.fx, cam.fy, cam.cx,
                cam.cy);
  const Eigen::Quaterniond& q = cam.world_R_camera;
  std::snprintf(camera, sizeof(camera), "%.9f,%.9f,%.9f,%.12f,%.12f,%.12f,%.12f",
                cam.world_p_camera.x(), cam.world_p_camera.y(), cam.world_p_camera.z(), q.x(),
                q.y(), q.z(), q.w());
  const std::string out = (scratch() / (std::string("seq_") + meshName(which))).string();
  const std::vector<std::string> args = {bin,
                                         "render",
                                         "--trajectory",
                                         trajectoryFile(),
                                         "--mesh",
                                         meshPath(which),
                                         "--size",
                                         "640x480",
                                         "--intrinsics",
                                         intrinsics,
                                         "--camera",
                                         camera,
                                         "--fps",
                                         "30",
                                         "--frames",
                                         "0:59",
                                         "--quiet",
                                         "-o",
                                         out + "/f_%03d.png"};
  render::SequenceOptions o;
  o.body.path = meshPath(which);
  o.settings.camera = cam;
  o.timeline.end_s = 3.0;
  o.timeline.fps = kFps;
  o.last_frame = kSequenceFrames - 1;
  o.output_pattern =
      (scratch() / (std::string("inproc_") + meshName(which)) / "f_%03d.png").string();
  double best_bare = 1e30, best_process = 1e30, best_inproc = 1e30;
  double cpu_bare = 1e30, cpu_process = 1e30, cpu_inproc = 1e30;
  for (auto _ : state) {
    Timer bare_timer;
    std::size_t hits = 0;
    for (int k = 0; k < kSequenceFrames; ++k) {
      bare.place(k / kFps);
      rtcCommitScene(bare.world.get());
      hits += bareFrame(bare.world.get(), cam);
    }
    benchmark::DoNotOptimize(hits);
    keepBest(best_bare, cpu_bare, bare_timer.wallMs(), bare_timer.cpuMs());
    const auto t0 = std::chrono::steady_clock::now();
    double child_cpu = 0;
    if (runProcess(args, child_cpu) != 0) {
      state.SkipWithError("dqpose render failed");
      return;
    }
    const double process_ms = msSince(t0);
    keepBest(best_process, cpu_process, process_ms, child_cpu);
    state.SetIterationTime(process_ms * 1e-3);
    Timer inproc_timer;
    render::renderSequence(o, poseAt);
    keepBest(best_inproc, cpu_inproc, inproc_timer.wallMs(), inproc_timer.cpuMs());
  }
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(out))
    files += e.path().extension() == ".png" ? 1 : 0;
  if (files != kSequenceFrames) state.SkipWithError("the process did not write 60 frames");
  state.counters["bare_ms"] = best_bare;
  state.counters["process_ms"] = best_process;
  state.counters["inproc_ms"] = best_inproc;
  state.counters["process_fps"] = kSequenceFrames * 1e3 / best_process;
  state.counters["ratio"] = best_process / best_bare;
  state.counters["bare_cpu_ms"] = cpu_bare;
  state.counters["process_cpu_ms"] = cpu_process;
  state.counters["inproc_cpu_ms"] = cpu_inproc;
  const std::string key = meshName(which);
  keepMin(key + "/seq/bare", best_bare);
  keepMin(key + "/seq/process", best_process);
  keepMin(key + "/seq/inproc", best_inproc);
  keepMin(key + "/seq/bare_cpu", cpu_bare);
  keepMin(key + "/seq/process_cpu", cpu_process);
  keepMin(key + "/seq/inproc_cpu", cpu_inproc);
}

/// Encoding alone: one rendered 640x480 frame to PNG at a zlib level (-1: EXR), CPU time and
/// bytes, to choose the level the sequences use (OutputOptions::png_compression).
void BM_Write(benchmark::State& state) {
  const int level = static_cast<int>(state.range(0));
  const bool exr = level < 0;
  render::RenderSettings s;
  s.camera = benchCamera();
  render::Timeline tl;
  render::Renderer r(mesh(0), poseAt, tl, s);
  const render::Image img = r.renderFrame(0);
  const std::string path = (scratch() / (exr ? "w.exr" : "w.png")).string();
  render::OutputOptions options;
  if (!exr) options.png_compression = level;
  for (auto _ : state) render::writeImage(path, img, options);
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
}

BENCHMARK(BM_Frame)
    ->ArgNames({"mesh", "shadows"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->MinTime(1.0)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BareEmbreeInstance)
    ->ArgName("mesh")
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sequence60)
    ->ArgName("mesh")
    ->Arg(0)
    ->Arg(1)
    ->Iterations(5)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Write)
    ->ArgName("png_level")
    ->Arg(0)
    ->Arg(1)
    ->Arg(6)
    ->Arg(9)
    ->Arg(-1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  auto get = [](const std::string& k) {
    auto it = results().find(k);
    return it == results().end() ? std::nan("") : it->second;
  };
  std::printf(
      "\nSummary (%d threads, %dx%d, spp 1; best of interleaved runs; wall ms, CPU ms of all "
      "threads in []):\n",
      tbb::info::default_concurrency(), kWidth, kHeight);
  const double primary = static_cast<double>(kWidth) * kHeight;
  auto verdict = [](double value, double limit, bool at_most) {
    return std::isnan(value) ? "n/a"
                             : ((at_most ? value <= limit : value >= limit) ? "met" : "NOT met");
  };
  std::printf(
      "| mesh  | bare Embree frame     | render frame          | render/bare wall [cpu] | shadows "
      "frame         | 60 frames bare        | dqpose process (60 PNG) | fps   | process/bare wall "
      "[cpu] | in-process            |\n");
  std::printf(
      "|-------|-----------------------|-----------------------|------------------------|----------"
      "-------------|-----------------------|-------------------------|-------|--------------------"
      "-----|-----------------------|\n");
  for (int which = 0; which < 2; ++which) {
    const std::string m = meshName(which);
    const double bare = get(m + "/plain/bare"), plain = get(m + "/plain/render");
    const double bare_cpu = get(m + "/plain/bare_cpu"), plain_cpu = get(m + "/plain/render_cpu");
    const double shadow = get(m + "/shadows/render"), shadow_cpu = get(m + "/shadows/render_cpu");
    const double bare60 = get(m + "/seq/bare"), process = get(m + "/seq/process"),
                 inproc = get(m + "/seq/inproc");
    const double bare60_cpu = get(m + "/seq/bare_cpu"), process_cpu = get(m + "/seq/process_cpu");
    const double inproc_cpu = get(m + "/seq/inproc_cpu");
    std::printf(
        "| %-5s | %6.2f [%6.2f] %4.0fMr/s | %6.2f [%6.2f] %4.0fMr/s | %5.2f [%5.2f]          | "
        "%6.2f [%6.2f] %4.0fMr/s | %6.0f [%6.0f]       | %6.0f [%6.0f]         | %5.1f | %5.2f "
        "[%5.2f]           | %6.0f [%6.0f]       |\n",
        m.c_str(), bare, bare_cpu, primary * 1e-3 / bare, plain, plain_cpu, primary * 1e-3 / plain,
        plain / bare, plain_cpu / bare_cpu, shadow, shadow_cpu,
        get(m + "/shadows/rays") * 1e-3 / shadow, bare60, bare60_cpu, process, process_cpu,
        60e3 / process, process / bare60, process_cpu / bare60_cpu, inproc, inproc_cpu);
  }
  std::printf("Targets (spp 1, no shadows):\n");
  for (int which = 0; which < 2; ++which) {
    const std::string m = meshName(which);
    const double frame_ratio = get(m + "/plain/render") / get(m + "/plain/bare");
    const double frame_ratio_cpu = get(m + "/plain/render_cpu") / get(m + "/plain/bare_cpu");
    const double fps = 60e3 / get(m + "/seq/process");
    const double seq_ratio = get(m + "/seq/process") / get(m + "/seq/bare");
    const double seq_ratio_cpu = get(m + "/seq/process_cpu") / get(m + "/seq/bare_cpu");
    std::printf(
        "  %-5s render/bare <= 1.5: wall %.2f (%s), cpu %.2f (%s) | end to end >= 150 fps: %.1f "
        "(%s) | "
        "process/bare <= 1.6: wall %.2f (%s), cpu %.2f (%s)\n",
        m.c_str(), frame_ratio, verdict(frame_ratio, 1.5, true), frame_ratio_cpu,
        verdict(frame_ratio_cpu, 1.5, true), fps, verdict(fps, 150, false), seq_ratio,
        verdict(seq_ratio, 1.6, true), seq_ratio_cpu, verdict(seq_ratio_cpu, 1.6, true));
  }
  std::error_code ec;
  std::filesystem::remove_all(scratch(), ec);
  benchmark::Shutdown();
  return 0;
}
