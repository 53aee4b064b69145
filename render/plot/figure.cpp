// The gnuplot figure of `dqpose plot` (render/plot/figure.h).
#include "render/plot/figure.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <vector>

#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/temp_files.h"
#include "fusion/io/text_scan.h"

namespace dqpose::render::plot {
namespace {

constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                    "#8c564b", "#e377c2", "#17becf", "#bcbd22"};
constexpr std::size_t kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);
constexpr const char* kReferenceColor = "#5a5a5a";
constexpr const char* kGapColor = "#e2e2e2";
constexpr int kRowHeightPx = 360;
constexpr int kLegendBasePx = 56;
constexpr int kLegendLinePx = 24;
constexpr int kLegendColumns = 3;
constexpr int kTitlePx = 34;

/// A gnuplot string literal: single quotes, '' for a quote (no other escapes apply).
std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "''";
    else if (c != '\n')
      out += c;
  }
  return out + "'";
}

void appendNumber(std::string& out, double v, const char* format = "%.10g") {
  if (!std::isfinite(v)) {
    out += "NaN";
    return;
  }
  char buf[40];
  std::snprintf(buf, sizeof(buf), format, v);
  out += buf;
}

/// A datablock: rows of `columns(k)` for k in [0, n), a NaN row after every gap step of t_s.
void appendBlock(std::string& out, const std::string& name, const std::vector<double>& t_s,
                 std::size_t width,
                 const std::function<void(std::size_t, std::vector<double>&)>& columns) {
  const std::vector<std::size_t> gaps = gapSteps(t_s);
  std::size_t next_gap = 0;
  std::vector<double> row;
  out += name + " << EOD\n";
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    row.clear();
    columns(k, row);
    appendNumber(out, t_s[k], "%.12g");
    for (double v : row) {
      out += ' ';
      appendNumber(out, v);
    }
    out += '\n';
    if (next_gap < gaps.size() && gaps[next_gap] == k) {
      ++next_gap;
      for (std::size_t c = 0; c < width; ++c) out += c ? " NaN" : "NaN";
      out += '\n';
    }
  }
  out += "EOD\n";
}

struct SeriesStyle {
  std::string color;
  SeriesRole role = SeriesRole::kCurve;
};

/// "with ... lc rgb ..." for a series.
std::string withStyle(const SeriesStyle& s) {
  switch (s.role) {
    case SeriesRole::kRaw:
      return "with points pt 7 ps 0.7 lc rgb '" + s.color + "'";
    case SeriesRole::kReference:
      return "with lines lw 2.5 lc rgb '" + s.color + "'";
    case SeriesRole::kCurve:
      break;
  }
  return "with lines lw 1.5 lc rgb '" + s.color + "'";
}

/// One panel: gnuplot settings and the plot clauses (none: the panel is left out).
struct Panel {
  std::string title, xlabel, ylabel;
  bool time_axis = true;
  bool equal_axes = false;
  bool log_y = false;
  std::string xrange;  ///< panels without a time axis; empty: automatic
  std::string yrange;  ///< e.g. "[-1.05:1.05]"; empty: automatic
  std::vector<std::string> plots;
};

class ScriptWriter {
 public:
  ScriptWriter(const FigureData& figure, const FigureOptions& options)
      : fig_(figure), options_(options) {
    // Colours: every log but the reference in order, then error tables that score no drawn log.
    std::size_t next = 0;
    for (const PoseSeries& s : fig_.poses) {
      pose_styles_.push_back(
          {s.role == SeriesRole::kReference ? kReferenceColor : kPalette[next++ % kPaletteSize],
           s.role});
    }
    for (const ErrorSeries& e : fig_.errors) {
      std::string color;
      for (std::size_t i = 0; i < fig_.poses.size(); ++i) {
        if (fig_.poses[i].role != SeriesRole::kReference && fig_.poses[i].label == e.label)
          color = pose_styles_[i].color;
      }
      const bool own = color.empty();
      if (own) color = kPalette[next++ % kPaletteSize];
      error_styles_.push_back({color, SeriesRole::kCurve});
      error_has_own_entry_.push_back(own);
    }
  }

  std::string time_label() const {
    return fig_.origin_ns == 0 ? std::string("t [s]") : std::string("t - t0 [s]");
  }

  void data(std::string& out) const {
    for (std::size_t i = 0; i < fig_.poses.size(); ++i) {
      const PoseSeries& s = fig_.poses[i];
      appendBlock(out, "$P" + std::to_string(i), s.t_s, 8,
                  [&](std::size_t k, std::vector<double>& row) {
                    row = {s.position_m[k].x(),     s.position_m[k].y(),    s.position_m[k].z(),
                           s.rotation.angle_deg[k], s.rotation.axis[k].x(), s.rotation.axis[k].y(),
                           s.rotation.axis[k].z()};
                  });
      const AngularVelocityTable& w = s.angular_velocity;
      appendBlock(out, "$W" + std::to_string(i), w.t_s, 5,
                  [&](std::size_t k, std::vector<double>& row) {
                    const Eigen::Vector3d& o = w.omega_body_rad_s[k];
                    row = {o.x(), o.y(), o.z(), o.norm()};
                  });
    }
    for (std::size_t i = 0; i < fig_.errors.size(); ++i) {
      const ErrorSeries& e = fig_.errors[i];
      appendBlock(out, "$E" + std::to_string(i), e.t_s, 5,
                  [&](std::size_t k, std::vector<double>& row) {
                    row = {1e3 * e.ape_translation_m[k], e.ape_rotation_deg[k],
                           1e3 * e.ape_translation_rms_m[k], e.ape_rotation_rms_deg[k]};
                  });
      appendBlock(out, "$R" + std::to_string(i), e.rpe_t_s, 5,
                  [&](std::size_t k, std::vector<double>& row) {
                    row = {1e3 * e.rpe_translation_m[k], e.rpe_rotation_deg[k],
                           1e3 * e.rpe_translation_rms_m[k], e.rpe_rotation_rms_deg[k]};
                  });
    }
  }

  /// The panel rows, in order (rows without any plot are dropped).
  std::vector<std::vector<Panel>> rows() const {
    std::vector<std::vector<Panel>> rows;
    auto add = [&](std::vector<Panel> row) {
      std::erase_if(row, [](const Panel& p) { return p.plots.empty(); });
      if (!row.empty()) rows.push_back(std::move(row));
    };
    const char* axes = "xyz";
    std::vector<Panel> position, axis, omega;
    for (int c = 0; c < 3; ++c) {
      const std::string a(1, axes[c]);
      position.push_back(posePanel("position " + a + " (world)", a + " [m]", 2 + c, false));
      Panel p = posePanel("rotation axis " + a + " (world)", "axis " + a + " (unit vector)", 6 + c,
                          false);
      p.yrange = "[-1.05:1.05]";
      axis.push_back(p);
      omega.push_back(
          posePanel("angular velocity " + a + " (body)", "ω " + a + " [rad/s]", 2 + c, true));
    }
    add(position);
    add(axis);
    add(omega);
    Panel top = posePanel("top view (world)", "y [m]", 0, false);
    top.time_axis = false;
    top.equal_axes = true;
    top.xlabel = "x [m]";
    topViewRanges(top);
    add({posePanel("rotation angle", "angle [deg]", 5, false),
         posePanel("|ω| (body)", "|ω| [rad/s]", 5, true), top});
    add({errorPanel("APE translation", "error [mm]", "$E", 2),
         errorPanel("APE rotation", "error [deg]", "$E", 3)});
    add({errorPanel("RPE translation, at each pair's first pose", "error [mm]", "$R", 2),
         errorPanel("RPE rotation, at each pair's first pose", "error [deg]", "$R", 3)});
    return rows;
  }

  /// The legend entries (dummy plots at y = 2, outside the legend panel's y range).
  std::vector<std::string> legend() const {
    std::vector<std::string> entries;
    std::vector<std::size_t> order = drawOrder();
    for (std::size_t i : order) {
      const PoseSeries& s = fig_.poses[i];
      std::string label = s.label;
      const char* role = s.role == SeriesRole::kRaw         ? "raw"
                         : s.role == SeriesRole::kReference ? "reference"
                                                            : nullptr;
      if (role && label != role) label += std::string(" (") + role + ")";
      label += "; ω: ";
      label += angularVelocitySourceName(s.angular_velocity.source);
      entries.push_back("2 " + withStyle(pose_styles_[i]) + " title " + quote(label));
    }
    for (std::size_t i = 0; i < fig_.errors.size(); ++i) {
      if (!error_has_own_entry_[i]) continue;
      entries.push_back("2 " + withStyle(error_styles_[i]) + " title " +
                        quote(fig_.errors[i].label + " (per-pose errors)"));
    }
    if (!fig_.gaps.empty()) {
      entries.push_back("2 with boxes fs solid 1.0 noborder fc rgb '" + std::string(kGapColor) +
                        "' title 'gap in the data'");
    }
    return entries;
  }

  std::string title() const {
    std::string t = options_.title;
    if (fig_.origin_ns != 0)
      t += (t.empty() ? "" : "    ") + ("t0 = " + fusion::formatTimestamp(fig_.origin_ns) + " s");
    return t;
  }

  std::string gapObjects() const {
    std::string out;
    int id = 1;
    for (const Interval& g : fig_.gaps) {
      out += "set object " + std::to_string(id++) + " rect from first ";
      appendNumber(out, g.begin_s, "%.12g");
      out += ", graph 0 to first ";
      appendNumber(out, g.end_s, "%.12g");
      out += ", graph 1 behind fc rgb '" + std::string(kGapColor) + "' fs solid 1.0 noborder\n";
    }
    return out;
  }

  std::string xrange() const {
    if (!fig_.start_s && !fig_.end_s) return "set autoscale x\nset autoscale xfix\n";
    std::string out = "set xrange [";
    if (fig_.start_s) appendNumber(out, *fig_.start_s, "%.12g");
    out += ":";
    if (fig_.end_s) appendNumber(out, *fig_.end_s, "%.12g");
    return out + "]\n";
  }

 private:
  /// Reference first (drawn under the others), then curves, then the raw streams' points.
  std::vector<std::size_t> drawOrder() const {
    std::vector<std::size_t> order;
    for (SeriesRole role : {SeriesRole::kReference, SeriesRole::kCurve, SeriesRole::kRaw}) {
      for (std::size_t i = 0; i < fig_.poses.size(); ++i) {
        if (fig_.poses[i].role == role) order.push_back(i);
      }
    }
    return order;
  }

  /// Column `column` of $P (omega = false) or $W (omega = true) over time; column 0: the top
  /// view (x, y). A series without a finite value there is left out (gnuplot refuses a plot
  /// whose every point is undefined).
  Panel posePanel(const std::string& title, const std::string& ylabel, int column,
                  bool omega) const {
    Panel p;
    p.title = title;
    p.ylabel = ylabel;
    p.xlabel = time_label();
    for (std::size_t i : drawOrder()) {
      const PoseSeries& s = fig_.poses[i];
      bool any = false;
      if (omega) {
        any = !s.angular_velocity.t_s.empty();
      } else if (column >= 6) {
        for (const Eigen::Vector3d& a : s.rotation.axis) any = any || std::isfinite(a.x());
      } else {
        any = !s.t_s.empty();
      }
      if (!any) continue;
      const std::string block = (omega ? "$W" : "$P") + std::to_string(i);
      const std::string using_ = column == 0 ? "2:3" : "1:" + std::to_string(column);
      p.plots.push_back(block + " using " + using_ + " " + withStyle(pose_styles_[i]) + " notitle");
    }
    return p;
  }

  /// A square window with equal scales around every position shown (a narrow path would
  /// otherwise make a sliver of a panel).
  void topViewRanges(Panel& p) const {
    double lo_x = INFINITY, hi_x = -INFINITY, lo_y = INFINITY, hi_y = -INFINITY;
    for (const PoseSeries& s : fig_.poses) {
      for (const Eigen::Vector3d& v : s.position_m) {
        lo_x = std::min(lo_x, v.x());
        hi_x = std::max(hi_x, v.x());
        lo_y = std::min(lo_y, v.y());
        hi_y = std::max(hi_y, v.y());
      }
    }
    if (!(lo_x <= hi_x)) return;
    const double half = std::max({0.5 * (hi_x - lo_x), 0.5 * (hi_y - lo_y), 1e-3}) * 1.08;
    const double cx = 0.5 * (lo_x + hi_x), cy = 0.5 * (lo_y + hi_y);
    auto range = [](double c, double h) {
      std::string r = "[";
      appendNumber(r, c - h);
      r += ":";
      appendNumber(r, c + h);
      return r + "]";
    };
    p.xrange = range(cx, half);
    p.yrange = range(cy, half);
  }

  Panel errorPanel(const std::string& title, const std::string& ylabel, const std::string& block,
                   int column) const {
    Panel p;
    p.title = title;
    p.ylabel = ylabel;
    p.xlabel = time_label();
    p.log_y = options_.log_errors;
    char window[96];
    std::snprintf(window, sizeof(window), " (thin: each pose; thick: RMS over %.3g s)",
                  fig_.error_window_s);
    p.title += window;
    std::vector<std::string> rms;
    for (std::size_t i = 0; i < fig_.errors.size(); ++i) {
      const ErrorSeries& e = fig_.errors[i];
      const std::vector<double>& values =
          block == "$E" ? (column == 2 ? e.ape_translation_m : e.ape_rotation_deg)
                        : (column == 2 ? e.rpe_translation_m : e.rpe_rotation_deg);
      const bool any = std::any_of(values.begin(), values.end(),
                                   [&](double v) { return p.log_y ? v > 0.0 : std::isfinite(v); });
      if (!any) continue;
      // Each error thin and faint (alpha 0xA0 of 0xFF transparent), its running RMS on top.
      const std::string color = error_styles_[i].color.substr(1);
      p.plots.push_back(block + std::to_string(i) + " using 1:" + std::to_string(column) +
                        " with lines lw 0.8 lc rgb '#A0" + color + "' notitle");
      rms.push_back(block + std::to_string(i) + " using 1:" + std::to_string(column + 2) +
                    " with lines lw 2.2 lc rgb '#" + color + "' notitle");
    }
    p.plots.insert(p.plots.end(), rms.begin(), rms.end());
    return p;
  }

  const FigureData& fig_;
  const FigureOptions& options_;
  std::vector<SeriesStyle> pose_styles_, error_styles_;
  std::vector<bool> error_has_own_entry_;
};

std::string terminal(ImageFormat format, int width, int height) {
  const std::string font = " noenhanced font 'DejaVu Sans,11'";
  switch (format) {
    case ImageFormat::kPng:
      return "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
             font + " background rgb 'white'\n";
    case ImageFormat::kSvg:
      return "set terminal svg size " + std::to_string(width) + "," + std::to_string(height) +
             font + " background rgb 'white'\n";
    case ImageFormat::kPdf:
      break;
  }
  char size[64];
  std::snprintf(size, sizeof(size), "%.3fin,%.3fin", width / 72.0,
                height / 72.0);  // one point per pixel
  return std::string("set terminal pdfcairo size ") + size + font + "\n";
}

std::string screen(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6f", v);
  return buf;
}

/// A private temporary file for gnuplot's output (in TMPDIR, registered for removal on SIGINT,
/// fusion/io/temp_files.h); removed on destruction. The image then goes to its destination
/// through fusion::OutputFile like every other output.
class ScratchImage {
 public:
  explicit ScratchImage(const std::string& extension) {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "dqpose-plot-XXXXXX").string() + extension;
    const int fd = ::mkstemps(pattern.data(), static_cast<int>(extension.size()));
    if (fd < 0)
      throw PlotError(pattern + ": cannot make a temporary file: " + std::strerror(errno));
    ::close(fd);
    path_ = pattern;
    slot_ = fusion::registerTempFile(path_);
  }
  ~ScratchImage() {
    fusion::unregisterTempFile(slot_);
    ::unlink(path_.c_str());
  }
  ScratchImage(const ScratchImage&) = delete;
  ScratchImage& operator=(const ScratchImage&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int slot_ = -1;
};

int legendHeight(std::size_t entries) {
  const int lines = static_cast<int>((entries + kLegendColumns - 1) / kLegendColumns);
  return kLegendBasePx + kLegendLinePx * std::max(lines, 1);
}

}  // namespace

std::optional<ImageFormat> imageFormatFromPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".png") return ImageFormat::kPng;
  if (ext == ".svg") return ImageFormat::kSvg;
  if (ext == ".pdf") return ImageFormat::kPdf;
  return std::nullopt;
}

int panelRows(const FigureData& figure) {
  const FigureOptions options;
  return static_cast<int>(ScriptWriter(figure, options).rows().size());
}

std::string gnuplotScript(const FigureData& figure, const FigureOptions& options,
                          const std::string& output_path, ImageFormat format) {
  const ScriptWriter writer(figure, options);
  const std::vector<std::vector<Panel>> rows = writer.rows();
  const std::vector<std::string> legend = writer.legend();
  const int legend_px = legendHeight(legend.size()) + (writer.title().empty() ? 0 : kTitlePx);
  const int row_count = std::max<int>(1, static_cast<int>(rows.size()));
  const int height =
      options.height_px > 0 ? options.height_px : legend_px + row_count * kRowHeightPx;
  const int width = std::max(options.width_px, 200);
  const double legend_h = std::min(0.5, static_cast<double>(legend_px) / height);
  const double row_h = (1.0 - legend_h) / row_count;

  std::string out = "# dqpose plot (render/plot/figure.cpp)\nset encoding utf8\n";
  out += terminal(format, width, height);
  out += "set output " + quote(output_path) + "\n";
  writer.data(out);
  out += "set multiplot\n";

  // The legend row.
  out += "set origin 0," + screen(1.0 - legend_h) + "\nset size 1," + screen(legend_h) + "\n";
  out +=
      "unset border\nunset tics\nunset xlabel\nunset ylabel\nset xrange [0:1]\nset yrange "
      "[10:11]\n";
  out += "set lmargin 2\nset rmargin 2\nset tmargin " +
         std::string(writer.title().empty() ? "0.5" : "2.5") + "\nset bmargin 0\n";
  if (!writer.title().empty()) out += "set title " + quote(writer.title()) + " font ',13'\n";
  out += "set key center center horizontal maxcols " + std::to_string(kLegendColumns) +
         " samplen 3 spacing 1.3 font ',12'\n";
  out += "plot ";
  for (std::size_t k = 0; k < legend.size(); ++k) out += (k ? ", " : "") + legend[k];
  out += legend.empty() ? "2 notitle\n" : "\n";

  // The panels.
  out +=
      "unset title\nunset key\nset border\nset tics\nset grid lc rgb '#d0d0d0'\nset autoscale y\n";
  out += "set lmargin 10\nset rmargin 3\nset tmargin 2.6\nset bmargin 3.4\n";
  const std::string gaps = writer.gapObjects();
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::vector<Panel>& row = rows[r];
    const double w = 1.0 / static_cast<double>(row.size());
    const double y = 1.0 - legend_h - static_cast<double>(r + 1) * row_h;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const Panel& p = row[c];
      out += "set origin " + screen(static_cast<double>(c) * w) + "," + screen(y) + "\n";
      out += std::string(p.equal_axes ? "set size ratio -1 " : "set size noratio ") + screen(w) +
             "," + screen(row_h) + "\n";
      out += "set title " + quote(p.title) + " font ',12'\n";
      out += "set xlabel " + quote(p.xlabel) + "\nset ylabel " + quote(p.ylabel) + "\n";
      out += p.yrange.empty() ? "set autoscale y\n" : "set yrange " + p.yrange + "\n";
      out += p.log_y ? "set logscale y\n" : "unset logscale y\n";
      if (p.time_axis) {
        out += writer.xrange();
        out += gaps;
      } else {
        out += p.xrange.empty() ? "set autoscale x\n" : "set xrange " + p.xrange + "\n";
      }
      out += "plot ";
      for (std::size_t k = 0; k < p.plots.size(); ++k) out += (k ? ", " : "") + p.plots[k];
      out += "\nunset object\n";
    }
  }
  out += "unset multiplot\nset output\n";
  return out;
}

void drawFigure(const FigureData& figure, const FigureOptions& options, const std::string& path) {
  const std::optional<ImageFormat> format = imageFormatFromPath(path);
  if (!format)
    throw fusion::InputError(path + ": unsupported plot format (use .png, .svg or .pdf)");
  const std::string program = requireGnuplot();
  fusion::OutputFile output(path);  // an unwritable name fails before gnuplot runs
  const ScratchImage scratch(std::filesystem::path(path).extension().string());
  runGnuplot(program, gnuplotScript(figure, options, scratch.path(), *format));
  std::string bytes;
  try {
    bytes = fusion::text::readFile(scratch.path()).view();
  } catch (const std::exception&) {
    bytes.clear();
  }
  if (bytes.empty()) throw PlotError(path + ": cannot write: gnuplot made no image");
  output.write(bytes);
  output.commit();
}

}  // namespace dqpose::render::plot
