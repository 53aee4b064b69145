// The gnuplot figure (render/plot/figure.h): what the script holds (data rows, gap breaks, gap
// shading, legend with the angular-velocity source, terminals), a real PNG / SVG / PDF from
// gnuplot (skipped with a message when gnuplot is not installed), and the errors when gnuplot is
// missing or fails, with nothing left behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "render/plot/figure.h"
#include "render/plot/gnuplot.h"
#include "render/plot/plot_data.h"
#include "support/run_binary.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::Not;

/// 2 s at 50 Hz with a dropout in (0.5, 1.0) s, as a raw stream and as a curve, and a reference.
render::plot::FigureData sampleFigure() {
  fusion::PoseLog log;
  for (int k = 0; k <= 100; ++k) {
    if (k > 25 && k < 50) continue;
    const double t = k / 50.0;
    log.t_ns.push_back(std::llround(t * 1e9));
    log.rotation.push_back(dq::quatExp(Eigen::Vector3d(0.2 * t, 0.5 * std::sin(t), t)));
    log.position.push_back(Eigen::Vector3d(std::cos(t), std::sin(t), 0.1 * t));
  }
  render::plot::FigureInputs in;
  in.curves.push_back({"fused", log});
  in.raw.push_back({"mocap", log});
  in.reference = render::plot::LabelledLog{"truth", log};
  return render::plot::prepareFigure(in);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(PlotScript, HoldsTheDataTheLegendAndTheGaps) {
  const render::plot::FigureData fig = sampleFigure();
  ASSERT_EQ(fig.gaps.size(), 1u);
  const std::string s =
      render::plot::gnuplotScript(fig, {}, "out.png", render::plot::ImageFormat::kPng);
  EXPECT_THAT(s, HasSubstr("set terminal pngcairo size 1800,"));
  EXPECT_THAT(s, HasSubstr("set output 'out.png'"));
  // $P0: 77 poses and one NaN row at the dropout; the datablock ends before the next one.
  const std::size_t begin = s.find("$P0 << EOD\n");
  ASSERT_NE(begin, std::string::npos);
  const std::string block = s.substr(begin, s.find("EOD\n", begin + 11) - begin);
  EXPECT_EQ(count(block, "\n") - 1, 77u + 1u) << block.substr(0, 200);
  EXPECT_EQ(count(block, "NaN NaN NaN NaN NaN NaN NaN NaN\n"), 1u);
  EXPECT_THAT(s, HasSubstr("'fused; ω: B-spline, analytic'"));
  EXPECT_THAT(s, HasSubstr("'mocap (raw); ω: finite differences'"));
  EXPECT_THAT(s, HasSubstr("'truth (reference); ω: finite differences'"));
  EXPECT_THAT(s, HasSubstr("'gap in the data'"));
  EXPECT_THAT(s, HasSubstr("set object 1 rect from first 0.5, graph 0 to first 1, graph 1 behind"));
  EXPECT_EQ(render::plot::panelRows(fig), 6);  // position, axis, omega, angle/|omega|/top, APE, RPE
  for (const char* panel :
       {"position x (world)", "rotation axis z (world)", "angular velocity y (body)",
        "rotation angle", "top view (world)", "APE translation", "RPE rotation"}) {
    EXPECT_THAT(s, HasSubstr(std::string("set title '") + panel)) << panel;
  }
  EXPECT_THAT(render::plot::gnuplotScript(fig, {}, "o.svg", render::plot::ImageFormat::kSvg),
              HasSubstr("set terminal svg size"));
  EXPECT_THAT(render::plot::gnuplotScript(fig, {}, "o.pdf", render::plot::ImageFormat::kPdf),
              HasSubstr("set terminal pdfcairo size 25.000in,"));
  // A quote in a label cannot end the gnuplot string.
  render::plot::FigureData quoted = fig;
  quoted.poses[0].label = "it's";
  EXPECT_THAT(render::plot::gnuplotScript(quoted, {}, "o.png", render::plot::ImageFormat::kPng),
              HasSubstr("'it''s; ω"));
}

TEST(PlotScript, ErrorTablesAloneMakeOnlyErrorPanels) {
  fusion::PoseErrorTable table;
  for (int k = 0; k < 50; ++k) {
    fusion::PoseErrorRow r;
    r.t_ns = 20'000'000LL * k;
    r.ape_translation_m = 1e-3 * k;
    r.ape_rotation_deg = 0.01 * k;
    table.rows.push_back(r);
  }
  render::plot::FigureInputs in;
  in.errors.push_back({"errors", table});
  const render::plot::FigureData fig = render::plot::prepareFigure(in);
  EXPECT_EQ(render::plot::panelRows(fig), 1);  // APE only: no RPE pairs in the table
  const std::string s =
      render::plot::gnuplotScript(fig, {}, "o.png", render::plot::ImageFormat::kPng);
  EXPECT_THAT(s, HasSubstr("'errors (per-pose errors)'"));
  EXPECT_THAT(s, Not(HasSubstr("position x")));
  EXPECT_THAT(s, Not(HasSubstr("gap in the data")));
}

TEST(PlotImageFormat, FromTheExtension) {
  EXPECT_EQ(render::plot::imageFormatFromPath("a/b.png"), render::plot::ImageFormat::kPng);
  EXPECT_EQ(render::plot::imageFormatFromPath("b.SVG"), render::plot::ImageFormat::kSvg);
  EXPECT_EQ(render::plot::imageFormatFromPath("b.pdf"), render::plot::ImageFormat::kPdf);
  EXPECT_FALSE(render::plot::imageFormatFromPath("b.jpg"));
  EXPECT_FALSE(render::plot::imageFormatFromPath("png"));
}

TEST(PlotDraw, GnuplotMakesEveryFormat) {
  if (!render::plot::findGnuplot())
    GTEST_SKIP() << "gnuplot is not installed (Debian: gnuplot-nox): no image made";
  const render::plot::FigureData fig = sampleFigure();
  test::ScratchDir dir;
  for (const char* name : {"f.png", "f.svg", "f.pdf"}) {
    SCOPED_TRACE(name);
    render::plot::FigureOptions options;
    options.width_px = 900;
    options.title = "test";
    render::plot::drawFigure(fig, options, dir.file(name));
    const std::string bytes = test::slurp(dir.file(name));
    const std::string name_s(name);
    const std::string magic = name_s.ends_with(".png")   ? "\x89PNG\r\n\x1a\n"
                              : name_s.ends_with(".pdf") ? "%PDF-"
                                                         : "<?xml";
    EXPECT_EQ(bytes.substr(0, magic.size()), magic);
    EXPECT_GT(bytes.size(), 5000u);
  }
  EXPECT_EQ(dir.list(),
            (std::vector<std::string>{"f.pdf", "f.png", "f.svg"}));  // no temporary left
}

/// Sets an environment variable for the scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_, old_->c_str(), 1);
    else
      ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(PlotDraw, MissingOrFailingGnuplotIsAClearErrorAndLeavesNothing) {
  const render::plot::FigureData fig = sampleFigure();
  test::ScratchDir dir;
  {
    const ScopedEnv env("DQPOSE_GNUPLOT", "/nonexistent/gnuplot");
    EXPECT_FALSE(render::plot::findGnuplot());
    try {
      render::plot::drawFigure(fig, {}, dir.file("f.png"));
      ADD_FAILURE() << "no error";
    } catch (const render::plot::PlotError& e) {
      EXPECT_THAT(e.what(), HasSubstr("gnuplot not found"));
    }
  }
  {
    const ScopedEnv env("PATH", "/nonexistent");
    const ScopedEnv none("DQPOSE_GNUPLOT", "");
    try {
      render::plot::requireGnuplot();
      ADD_FAILURE() << "no error";
    } catch (const render::plot::PlotError& e) {
      EXPECT_THAT(e.what(), HasSubstr("install Debian's gnuplot-nox"));
    }
  }
  {
    const ScopedEnv env("DQPOSE_GNUPLOT", "/bin/false");  // runs, fails
    EXPECT_THROW(render::plot::drawFigure(fig, {}, dir.file("f.png")), render::plot::PlotError);
  }
  EXPECT_TRUE(dir.list().empty());
}

}  // namespace
