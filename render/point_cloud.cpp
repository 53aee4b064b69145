#include "render/point_cloud.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/io/text_scan.h"
#include "render/errors.h"
#include "render/mesh_loader.h"

namespace dqpose::render {
namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool isTextCloud(const std::string& path) {
  const std::string ext = lowerExtension(path);
  return ext == ".xyz" || ext == ".txt" || ext == ".pts" || ext == ".asc" || ext == ".csv";
}

bool isSeparator(char c) { return c == ' ' || c == '\t' || c == ',' || c == ';' || c == '\r'; }

/// Splits a line into tokens at separators, after cutting `#` and `//` comments.
std::vector<std::string_view> tokens(std::string_view line) {
  const std::size_t hash = line.find('#');
  if (hash != std::string_view::npos) line = line.substr(0, hash);
  const std::size_t slashes = line.find("//");
  if (slashes != std::string_view::npos) line = line.substr(0, slashes);
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSeparator(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !isSeparator(line[j])) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

bool isInteger(std::string_view token) {
  return !token.empty() &&
         std::all_of(token.begin(), token.end(), [](char c) { return c >= '0' && c <= '9'; });
}

PointCloud readTextCloud(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  PointCloud cloud;
  cloud.source = path;
  std::string line;
  int line_no = 0;
  bool first_data_line = true;
  while (std::getline(in, line)) {
    ++line_no;
    const std::vector<std::string_view> t = tokens(line);
    if (t.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    if (first_data_line && t.size() == 1 && isInteger(t[0])) {  // .pts point count
      first_data_line = false;
      continue;
    }
    first_data_line = false;
    if (t.size() < 3)
      throw InputError(where + "expected at least 3 numbers (x y z), got " +
                       std::to_string(t.size()));
    double xyz[3];
    for (int k = 0; k < 3; ++k) {
      const std::string_view token = t[static_cast<std::size_t>(k)];
      switch (fusion::text::parseDouble(token, xyz[k])) {  // the readers' one number parser
        case fusion::text::NumberStatus::kOk:
          break;
        case fusion::text::NumberStatus::kNotFinite:
          throw InputError(where + "coordinate is not finite: " + fusion::text::quoted(token));
        case fusion::text::NumberStatus::kOutOfRange:
          throw InputError(where + "coordinate too large: " + fusion::text::quoted(token));
        default:
          throw InputError(where + "not a number: " + fusion::text::quoted(token));
      }
      if (std::abs(xyz[k]) > kMaxCoordinate) {
        throw InputError(where + "coordinate too large: " + fusion::text::quoted(token));
      }
    }
    cloud.positions.emplace_back(static_cast<float>(xyz[0]), static_cast<float>(xyz[1]),
                                 static_cast<float>(xyz[2]));
  }
  if (in.bad()) throw InputError(path + ": read error");
  if (cloud.positions.empty()) throw InputError(path + ": the file has no points");
  return cloud;
}

/// Bytes of one PLY scalar type; 0 for an unknown name.
std::size_t plyTypeSize(std::string_view type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" ||
      type == "float32") {
    return 4;
  }
  if (type == "double" || type == "float64") return 8;
  return 0;
}

/// Refuses a PLY file with fewer element rows than its header declares (assimp reads a
/// truncated file silently, with the missing points left out). ASCII: one row per line, each
/// with at least as many numbers as the element has scalar properties. Binary: the body must be
/// as long as its rows (checked when every property of every element has a fixed size).
void checkPlyComplete(const std::string& path) {
  const fusion::text::FileBuffer buffer = fusion::text::readFile(path);
  fusion::text::LineReader lines(buffer.view());
  struct Element {
    std::string name;
    std::uint64_t count = 0;
    std::size_t scalars = 0;  // scalar properties
    std::size_t row_bytes = 0;
    bool fixed = true;  // no list property
    int line = 0;
  };
  std::vector<Element> elements;
  std::string_view line;
  std::string format;
  bool ended = false;
  std::string_view f[6];
  while (lines.next(line)) {
    const std::size_t n = fusion::text::splitBlanks(line, f, 6);
    if (n == 0) continue;
    if (f[0] == "end_header") {
      ended = true;
      break;
    }
    if (f[0] == "format" && n >= 2) format = std::string(f[1]);
    if (f[0] == "element" && n >= 3) {
      std::int64_t count = 0;
      const bool counted =
          fusion::text::parseInt64(f[2], count) == fusion::text::NumberStatus::kOk && count >= 0;
      if (!counted) return;  // assimp refuses the header itself
      elements.push_back(
          {std::string(f[1]), static_cast<std::uint64_t>(count), 0, 0, true, lines.number()});
    }
    if (f[0] == "property" && n >= 3 && !elements.empty()) {
      if (f[1] == "list") {
        elements.back().fixed = false;
      } else {
        ++elements.back().scalars;
        const std::size_t bytes = plyTypeSize(f[1]);
        elements.back().row_bytes += bytes;
        if (bytes == 0) elements.back().fixed = false;
      }
    }
  }
  if (!ended) return;  // the mesh loader refuses a header without end_header
  for (const Element& e : elements) {
    if (e.count > buffer.size()) return;  // the mesh loader says "more than a N-byte file can hold"
  }
  auto truncated = [&](const Element& e, std::uint64_t found, int at_line) {
    throw InputError(path, at_line,
                     "truncated PLY file: the header (line " + std::to_string(e.line) +
                         ") declares " + std::to_string(e.count) + " " + e.name +
                         " rows, the file holds " + std::to_string(found));
  };
  if (format == "ascii") {
    for (const Element& e : elements) {
      std::uint64_t found = 0;
      while (found < e.count) {
        if (!lines.next(line))
          truncated(e, found, lines.number() + 1);  // where the next row was due
        const std::size_t n = fusion::text::splitBlanks(line, f, 6);
        if (n == 0) continue;  // blank lines carry no row
        if (e.fixed && n < std::min<std::size_t>(e.scalars, 6)) {
          throw InputError(path, lines.number(),
                           e.name + " row " + std::to_string(found + 1) + " has " +
                               std::to_string(n) + " numbers, the header declares " +
                               std::to_string(e.scalars) + " properties (truncated row?)");
        }
        ++found;
      }
    }
    return;
  }
  // Binary: the body starts after the header's line.
  std::uint64_t needed = 0;
  for (const Element& e : elements) {
    if (!e.fixed) return;  // rows of variable size: only assimp can tell
    needed += e.count * e.row_bytes;
  }
  const std::string_view rest = buffer.view();
  const std::size_t header_end = rest.find("end_header");
  const std::size_t body = rest.find('\n', header_end);
  const std::uint64_t have = body == std::string_view::npos ? 0 : rest.size() - body - 1;
  if (have < needed) {
    throw InputError(path, "truncated PLY file: the header declares " + std::to_string(needed) +
                               " bytes of rows, the file holds " + std::to_string(have));
  }
}

}  // namespace

PointCloud loadPointCloud(const std::string& path) {
  if (isTextCloud(path)) return readTextCloud(path);
  if (lowerExtension(path) == ".ply") {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) checkPlyComplete(path);
  }
  return loadModelVertices(path);
}

double estimatePointSpacing(const PointCloud& cloud, int max_samples) {
  const std::size_t n = cloud.positions.size();
  if (n < 2 || max_samples < 1) return 0.0;
  Eigen::AlignedBox3d box;
  for (const auto& p : cloud.positions) box.extend(p.cast<double>());
  const Eigen::Vector3d extent = box.sizes();
  const double diag = extent.norm();
  if (!(diag > 0)) return 0.0;
  // Cell size: as if the points covered the box's largest face evenly (clouds are mostly
  // surface samples), at about two points per cell.
  Eigen::Vector3d sorted = extent;
  std::sort(sorted.data(), sorted.data() + 3);
  const double area = std::max(sorted[2] * std::max(sorted[1], diag * 1e-3), diag * diag * 1e-6);
  double cell = std::sqrt(2.0 * area / static_cast<double>(n));
  cell = std::max(cell, diag * 1e-6);
  const Eigen::Vector3d origin = box.min();
  auto cellOf = [&](const Eigen::Vector3d& p) {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) {
      c[k] = static_cast<int>(std::min(std::floor((p[k] - origin[k]) / cell), 2.0e6));
    }
    return c;
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c[0])) << 42) ^
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c[1])) << 21) ^
           static_cast<std::uint64_t>(static_cast<std::uint32_t>(c[2]));
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> grid(n);
  for (std::size_t i = 0; i < n; ++i) {
    grid[i] = {key(cellOf(cloud.positions[i].cast<double>())), static_cast<std::uint32_t>(i)};
  }
  std::sort(grid.begin(), grid.end());

  const std::size_t samples = std::min<std::size_t>(n, static_cast<std::size_t>(max_samples));
  std::vector<double> nearest;
  nearest.reserve(samples);
  constexpr int kMaxRing = 6;
  for (std::size_t s = 0; s < samples; ++s) {
    const std::size_t i = s * n / samples;  // deterministic, evenly spread over the file order
    const Eigen::Vector3d p = cloud.positions[i].cast<double>();
    const Eigen::Vector3i c = cellOf(p);
    double best2 = std::numeric_limits<double>::infinity();
    for (int ring = 0; ring <= kMaxRing; ++ring) {
      for (int dx = -ring; dx <= ring; ++dx) {
        for (int dy = -ring; dy <= ring; ++dy) {
          for (int dz = -ring; dz <= ring; ++dz) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != ring)
              continue;  // shell only
            const Eigen::Vector3i cc = c + Eigen::Vector3i(dx, dy, dz);
            if ((cc.array() < 0).any()) continue;
            const std::uint64_t k = key(cc);
            auto it =
                std::lower_bound(grid.begin(), grid.end(), std::make_pair(k, std::uint32_t{0}));
            for (; it != grid.end() && it->first == k; ++it) {
              if (it->second == i) continue;
              const double d2 = (cloud.positions[it->second].cast<double>() - p).squaredNorm();
              if (d2 > 0 && d2 < best2) best2 = d2;
            }
          }
        }
      }
      // Points in shells beyond `ring` are at least ring * cell away.
      if (best2 <= (ring * cell) * (ring * cell)) break;
    }
    if (std::isfinite(best2)) nearest.push_back(std::sqrt(best2));
  }
  if (nearest.empty()) return 0.0;
  std::nth_element(nearest.begin(),
                   nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2),
                   nearest.end());
  return nearest[nearest.size() / 2];
}

float defaultPointRadius(const PointCloud& cloud) {
  const double spacing = estimatePointSpacing(cloud);
  if (spacing > 0) return static_cast<float>(0.5 * spacing);
  Eigen::AlignedBox3d box;
  for (const auto& p : cloud.positions) box.extend(p.cast<double>());
  const double diag = cloud.positions.empty() ? 0.0 : box.sizes().norm();
  return diag > 0 ? static_cast<float>(0.01 * diag) : 0.01f;
}

}  // namespace dqpose::render
