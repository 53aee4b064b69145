// Bad input never crashes: missing, empty, corrupt or hostile models (Debian's assimp
// test models), empty point clouds, non-finite vertices or poses, bad settings, and a camera
// that sees nothing (an empty frame, not an error).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "render/errors.h"
#include "render/mesh_loader.h"
#include "render/point_cloud.h"
#include "render/renderer.h"
#include "render/sequence.h"
#include "render_testing.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const char* kInvalidModels = "/usr/share/assimp/models/invalid";

render::RenderSettings validSettings() {
  render::RenderSettings s;
  s.camera = test::camera(16, 16, 20);
  return s;
}

TEST(BadInput, EveryAssimpInvalidModelIsRefusedOrLoadsCleanly) {
  if (!std::filesystem::exists(kInvalidModels)) GTEST_SKIP() << "assimp-testmodels not installed";
  int refused = 0, loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kInvalidModels)) {
    const std::string path = entry.path().string();
    SCOPED_TRACE(path);
    for (int as_points = 0; as_points < 2; ++as_points) {
      try {
        if (as_points) {
          const render::PointCloud c = render::loadPointCloud(path);
          EXPECT_GT(c.size(), 0u);
          for (const auto& p : c.positions) EXPECT_TRUE(p.allFinite());
        } else {
          const render::TriangleMesh m = render::loadMesh(path);
          EXPECT_GT(m.triangleCount(), 0u);
          for (const auto& t : m.triangles) {
            for (auto i : t) EXPECT_LT(i, m.vertexCount());
          }
        }
        ++loaded;
      } catch (const render::InputError& e) {
        EXPECT_THAT(e.what(), StartsWith(path + ":"));  // "FILE: ..." or "FILE:LINE: ..."
        ++refused;
      }
    }
  }
  EXPECT_GE(refused, 20);  // 14 files: all but malformed2.obj (a missing material) are broken
  EXPECT_LE(loaded, 4);
}

TEST(BadInput, MissingFileDirectoryAndEmptyFile) {
  test::ScratchDir dir;
  const std::string missing = dir.file("nope.obj");
  EXPECT_THAT([&] { render::loadMesh(missing); },
              ::testing::ThrowsMessage<render::InputError>(HasSubstr(missing + ": no such file")));
  EXPECT_THAT([&] { render::loadPointCloud(dir.file("nope.ply")); },
              ::testing::ThrowsMessage<render::InputError>(HasSubstr("no such file")));
  EXPECT_THAT([&] { render::loadPointCloud(dir.file("nope.xyz")); },
              ::testing::ThrowsMessage<render::InputError>(HasSubstr("no such file")));
  EXPECT_THAT([&] { render::loadMesh(dir.path().string()); },
              ::testing::ThrowsMessage<render::InputError>(HasSubstr("is a directory")));
  const std::string empty = dir.write("empty.stl", "");
  EXPECT_THAT([&] { render::loadMesh(empty); },
              ::testing::ThrowsMessage<render::InputError>(HasSubstr("empty")));
}

TEST(BadInput, CorruptFilesAreRefused) {
  test::ScratchDir dir;
  // Binary PLY cut in the middle of its data.
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float "
      "y\n"
      "property float z\nelement face 50\nproperty list uchar int vertex_indices\nend_header\n";
  ply += std::string(37, '\x01');
  const std::string truncated = dir.write("cut.ply", ply);
  EXPECT_THROW(render::loadMesh(truncated), render::InputError);
  // A PLY header that never ends (assimp 5.2 would loop forever).
  const std::string open_header =
      dir.write("open.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 5\n");
  EXPECT_THAT([&] { render::loadMesh(open_header); },
              ::testing::ThrowsMessage<render::InputError>(HasSubstr("end_header")));
  EXPECT_THROW(render::loadPointCloud(open_header), render::InputError);
  // end_header glued to the next byte: assimp 5.2 loops forever on it too (fuzz_point_cloud
  // found `ply\nformat ascii\nend_header\xf6`).
  for (const char* glued : {"end_header\xf6\n0 0 0\n", "end_headerx\n0 0 0\n"}) {
    const std::string path = dir.write(
        "glued.ply",
        std::string("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                    "property float z\n") +
            glued);
    EXPECT_THAT([&] { render::loadPointCloud(path); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr("end_header")));
    EXPECT_THROW(render::loadMesh(path), render::InputError);
  }
  // "ply" glued to the next byte, or in capitals, is still PLY to assimp (and loops without
  // end_header).
  for (const char* magic : {"ply\xff\tformat ascii 1.0\nelement vertex 3\n",
                            "PLY\nformat ascii 1.0\nelement vertex 3\n"}) {
    const std::string path = dir.write("magic.ply", magic);
    EXPECT_THAT([&] { render::loadPointCloud(path); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr("end_header")));
  }
  // An ASCII STL with a bad vertex (assimp leaks the half-built mesh: tools/sanitizers/lsan.supp).
  const std::string bad_vertex = dir.write(
      "bad.stl",
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex / 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
      "endfacet\nendsolid t\n");
  EXPECT_THROW(render::loadMesh(bad_vertex), render::InputError);
  // Random bytes with model extensions.
  std::string noise;
  for (int i = 0; i < 4096; ++i) noise.push_back(static_cast<char>((i * 7919 + 13) % 251));
  for (const char* name :
       {"noise.stl", "noise.obj", "noise.ply", "noise.glb", "noise.fbx", "noise.dae"}) {
    SCOPED_TRACE(name);
    const std::string path = dir.write(name, noise);
    try {
      const render::TriangleMesh m = render::loadMesh(path);
      // Some readers (ASCII OBJ) skip junk; whatever loads must be valid.
      for (const auto& p : m.positions) EXPECT_TRUE(p.allFinite());
    } catch (const render::InputError& e) {
      EXPECT_THAT(e.what(), StartsWith(path + ": "));
    }
  }
  // Faces pointing at vertices that do not exist.
  const std::string bad_index = dir.write("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_THROW(render::loadMesh(bad_index), render::InputError);
}

TEST(BadInput, OffBodiesThatDoNotMatchTheirHeaderAreRefused) {
  // assimp 5.2's OFF reader crashes (SIGSEGV) on a body like this one (found by fuzz_mesh).
  test::ScratchDir dir;
  const std::string prefix = "OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  const struct {
    const char* body;
    const char* message;
  } cases[] = {
      {":\n0\n0\n \n:", "7: a face line must start with its number of corners"},
      {"3 0 1 2\n", "7: the file ends after 1 of 4 faces"},
      {"3 0 1 2\n3 0 1 4\n3 0 2 3\n3 1 2 3\n", "8: vertex index '4' is not in [0, 4)"},
      {"3 0 1 2\n2 0 1\n3 0 2 3\n3 1 2 3\n",
       "8: a face line must start with its number of corners (3 or more), not '2'"},
      {"3 0 1 2\n3 0 1\n3 0 2 3\n3 1 2 3\n", "8: the face lists fewer corners than it declares"},
      {"3 0 1 2\n# a comment\n3 0 2 3\n3 1 2 3\n",
       "8: a '#' comment inside the vertex or face list"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.body);
    const std::string path = dir.write("bad.off", prefix + c.body);
    EXPECT_THAT([&] { render::loadMesh(path); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr(path + ":" + c.message)));
  }
  const std::string short_vertices = dir.write("short.off", "OFF 4 1 0\n0 0 0\n1 0\n");
  EXPECT_THAT([&] { render::loadMesh(short_vertices); },
              ::testing::ThrowsMessage<render::InputError>(
                  HasSubstr(":3: a vertex line needs three coordinates")));
  // The same file with a well-formed body loads (a comment before the counts, blank lines and a
  // colour after the indices are allowed).
  const std::string good = dir.write("good.off",
                                     "OFF\n# tetrahedron\n4 4 6\n0 0 0\n1 0 0\n\n0 1 0\n0 0 1\n3 0 "
                                     "2 1\n\n3 0 1 3\n3 0 3 2 255 0 0\n3 1 2 3\n");
  EXPECT_EQ(render::loadMesh(good).triangleCount(), 4u);
}

TEST(BadInput, HeadersDeclaringHugeCountsAreRefusedBeforeAllocating) {
  // assimp would allocate and zero every declared element (OutOfMemory.off: 16 GB).
  test::ScratchDir dir;
  const std::string ply =
      dir.write("huge.ply",
                "ply\nformat ascii 1.0\nelement vertex 900000000\nproperty float x\n"
                "property float y\nproperty float z\nend_header\n0 0 0\n");
  const std::string off = dir.write("huge.off", "OFF\n# a comment\n353535235358 6 0\n0 0 0\n");
  const std::string off2 = dir.write("huge2.off", "OFF 8 4000000000 0\n0 0 0\n");
  for (const std::string& path : {ply, off, off2}) {
    SCOPED_TRACE(path);
    EXPECT_THAT([&] { render::loadMesh(path); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr("can hold")));
    EXPECT_THAT([&] { render::loadPointCloud(path); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr("can hold")));
  }
  const std::string oom = std::string(kInvalidModels) + "/OutOfMemory.off";
  if (std::filesystem::exists(oom)) {
    EXPECT_THAT([&] { render::loadMesh(oom); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr("353535235358 vertices")));
  }
}

TEST(BadInput, NonFiniteAndHugeVerticesAreRefusedBeforeAnyMerging) {
  test::ScratchDir dir;
  // assimp's JoinIdenticalVertices would silently merge a NaN vertex with another one.
  for (const char* v : {"nan 1 0", "1e39 1 0", "1 -inf 0", "1e20 0 0"}) {
    SCOPED_TRACE(v);
    const std::string path =
        dir.write("bad.obj", std::string("v 0 0 0\nv 1 0 0\nv ") + v + "\nf 1 2 3\n");
    EXPECT_THAT([&] { render::loadMesh(path); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr("vertex 2")));
    EXPECT_THROW(render::loadPointCloud(path), render::InputError);
  }
  // In-memory bodies are checked by the scene too.
  render::TriangleMesh m = test::boxMesh({1, 1, 1});
  m.positions[3].y() = NAN;
  EXPECT_THROW(
      render::Renderer(m, test::constantPose({}), test::timeline(0, 0, 30), validSettings()),
      render::InputError);
}

TEST(BadInput, EmptyPointCloudsAreRefused) {
  test::ScratchDir dir;
  const std::string ply0 = dir.write("zero.ply",
                                     "ply\nformat ascii 1.0\nelement vertex 0\nproperty float "
                                     "x\nproperty float y\nproperty float z\nend_header\n");
  EXPECT_THROW(render::loadPointCloud(ply0), render::InputError);
  EXPECT_THROW(render::loadPointCloud(dir.write("empty.xyz", "\n\n# nothing\n")),
               render::InputError);
  render::PointBody none;
  none.radius = 0.1f;
  EXPECT_THROW(
      render::Renderer(none, test::constantPose({}), test::timeline(0, 0, 30), validSettings()),
      render::InputError);
  render::PointBody zero_radius = test::sphereBody(0.0f);
  EXPECT_THROW(render::Renderer(zero_radius, test::constantPose({}), test::timeline(0, 0, 30),
                                validSettings()),
               render::InputError);
}

TEST(BadInput, CameraBehindEverythingGivesAnEmptyFrame) {
  render::RenderSettings s;
  s.camera = test::camera(48, 32, 40);
  s.spp = 2;
  s.shading.shadows = true;
  s.draw_trajectory = true;
  // Body 3 m behind the camera (z < 0), moving; path behind too.
  render::Renderer r(test::boxMesh({0.5f, 0.5f, 0.5f}), test::circlePath(0.5, -3.0, 1.0, 2.0),
                     test::timeline(0, 1, 10), s);
  render::FrameStats stats;
  const render::Image img = r.renderFrame(4, &stats);
  EXPECT_EQ(stats.covered_pixels, 0u);
  for (float v : img.rgba) ASSERT_EQ(v, 0.0f);
}

TEST(BadInput, CameraInsideTheBodySeesItsInside) {
  // A camera inside a closed box sees the walls everywhere (no crash, full coverage).
  render::RenderSettings s;
  s.camera = test::camera(32, 32, 30);
  render::Renderer r(test::boxMesh({2, 2, 2}), test::constantPose({}), test::timeline(0, 0, 30), s);
  render::FrameStats stats;
  r.renderFrame(0, &stats);
  EXPECT_EQ(stats.covered_pixels, 32u * 32u);
}

TEST(BadInput, NonFinitePoseFromTheTrajectoryIsAnInputError) {
  render::RenderSettings s;
  s.camera = test::camera(16, 16, 20);
  const render::PoseSampler bad = [](double t) {
    render::Pose p;
    p.position = Eigen::Vector3d(0, 0, t > 0.5 ? NAN : 3.0);
    return p;
  };
  render::Renderer r(test::boxMesh({0.5f, 0.5f, 0.5f}), bad, test::timeline(0, 1, 4), s);
  EXPECT_NO_THROW(r.renderFrame(0));
  EXPECT_THAT([&] { r.renderFrame(3); },
              ::testing::ThrowsMessage<render::InputError>(HasSubstr("not finite")));
}

TEST(BadInput, SettingsOutOfRange) {
  auto expectBad = [](auto mutate) {
    render::RenderSettings s;
    s.camera = test::camera(16, 16, 20);
    render::Timeline t = test::timeline(0, 1, 10);
    mutate(s, t);
    EXPECT_THROW(render::Renderer(test::sphereBody(0.5f), test::constantPose({}), t, s),
                 render::InputError);
  };
  expectBad([](render::RenderSettings& s, render::Timeline&) { s.spp = 0; });
  expectBad([](render::RenderSettings& s, render::Timeline&) { s.spp = render::kMaxSpp + 1; });
  expectBad(
      [](render::RenderSettings& s, render::Timeline&) { s.ghosts = render::kMaxGhosts + 1; });
  expectBad([](render::RenderSettings& s, render::Timeline&) { s.shutter = -0.5; });
  expectBad([](render::RenderSettings& s, render::Timeline&) { s.motion_keys = 1; });
  expectBad([](render::RenderSettings& s, render::Timeline&) { s.shading.ao_samples = -1; });
  expectBad([](render::RenderSettings& s, render::Timeline&) { s.camera.fx = 0; });
  expectBad([](render::RenderSettings&, render::Timeline& t) { t.fps = 0; });
  expectBad([](render::RenderSettings&, render::Timeline& t) { t.end_s = NAN; });
}

TEST(BadInput, SequenceChecksEverythingBeforeWriting) {
  test::ScratchDir dir;
  render::SequenceOptions o;
  o.body.path = test::spotPath();
  o.settings.camera = test::camera(16, 16, 20);
  o.timeline = test::timeline(0, 1, 4);  // 5 frames
  const std::string out_dir = dir.file("out");
  auto expectRefused = [&](render::SequenceOptions bad, const std::string& what) {
    EXPECT_THAT([&] { render::renderSequence(bad, test::constantPose({})); },
                ::testing::ThrowsMessage<render::InputError>(HasSubstr(what)));
    EXPECT_FALSE(std::filesystem::exists(out_dir)) << what;
  };
  o.output_pattern = out_dir + "/f_%03d.png";
  {
    auto b = o;
    b.first_frame = 5;
    expectRefused(b, "after the last frame");
  }
  {
    auto b = o;
    b.output_pattern = out_dir + "/f.png";
    expectRefused(b, "no frame number");
  }
  {
    auto b = o;
    b.output_pattern = out_dir + "/f_%03d.jpg";
    expectRefused(b, "unsupported image format");
  }
  {
    auto b = o;
    b.output_pattern = out_dir + "/f_%s.png";
    expectRefused(b, "only %d-style");
  }
  {
    auto b = o;
    b.body.path = dir.file("missing.obj");
    expectRefused(b, "no such file");
  }
  {
    auto b = o;
    b.timeline.end_s = -1;
    expectRefused(b, "no frames");
  }
  {
    auto b = o;
    b.settings.spp = 0;
    expectRefused(b, "spp");
  }
  // A single frame may use a pattern without a number.
  auto one = o;
  one.first_frame = one.last_frame = 2;
  one.output_pattern = out_dir + "/only.png";
  const render::SequenceReport rep = render::renderSequence(one, test::constantPose({}));
  EXPECT_EQ(rep.frames_written, 1);
  EXPECT_TRUE(std::filesystem::exists(out_dir + "/only.png"));
}

}  // namespace
