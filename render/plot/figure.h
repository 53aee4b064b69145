// The figure of `dqpose plot`: FigureData (render/plot/plot_data.h) as one gnuplot script, and
// drawing it with gnuplot run as a subprocess (Debian's gnuplot-nox: pngcairo, svg, pdfcairo).
//
// Layout (panels present only when there is data for them), one row each, time on the x axes:
//   a legend row: every series, its role and where its angular velocity comes from;
//   position x | y | z [m] (world);  rotation axis x | y | z (unit vector, world);
//   angular velocity x | y | z [rad/s] (body);  rotation angle [deg] | |omega| [rad/s] | top view
//   (y over x [m], equal scales);  APE translation [mm] | APE rotation [deg];  RPE translation
//   [mm] | RPE rotation [deg] (at the start time of each pair).
// Curves are lines, raw streams points, the reference a grey line; an error series has the
// colour of the log it scores. Gaps (FigureData::gaps) are shaded grey in every time panel and
// break each series' line where that series itself has a gap.
#pragma once

#include <optional>
#include <string>

#include "render/plot/gnuplot.h"
#include "render/plot/plot_data.h"

namespace dqpose::render::plot {

enum class ImageFormat { kPng, kSvg, kPdf };

/// From the file name's extension (.png, .svg, .pdf; any case); nullopt for anything else.
std::optional<ImageFormat> imageFormatFromPath(const std::string& path);

struct FigureOptions {
  int width_px = 1800;      ///< the whole figure (PDF: one point per pixel)
  int height_px = 0;        ///< 0: from the number of panel rows
  std::string title;        ///< above the legend; empty: none
  bool log_errors = false;  ///< logarithmic error axes
};

/// The panel rows the figure has for `figure` (legend row not counted).
int panelRows(const FigureData& figure);

/// The gnuplot script (data inline, as datablocks) that draws `figure` into output_path.
std::string gnuplotScript(const FigureData& figure, const FigureOptions& options,
                          const std::string& output_path, ImageFormat format);

/// Draws the figure into `path` (format from its extension) with gnuplot (render/plot/gnuplot.h):
/// gnuplot writes a temporary file in the same folder, renamed onto `path` only when gnuplot
/// succeeded; nothing is left behind on failure. Throws fusion::InputError for an unknown
/// extension, PlotError when gnuplot is missing or fails.
void drawFigure(const FigureData& figure, const FigureOptions& options, const std::string& path);

}  // namespace dqpose::render::plot
