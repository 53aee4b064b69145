#include "fusion/io/calibration_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <type_traits>

#include "fusion/io/log_checks.h"
#include "fusion/io/output_file.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"

namespace dqpose::fusion {
namespace {

using calib::Calibration;
using YAML::Node;

constexpr const char* kFormatName = "dqpose-calibration";
constexpr int kFormatVersion = 1;
/// T_cam_imu's rotation block: ||R^T R - I||_F accepted up to this (Kalibr prints >= 8 digits).
constexpr double kOrthonormalTolerance = 1e-6;

/// A key of the parameter-set maps (observable, estimated) and its field.
struct ParameterKey {
  const char* name;
  bool calib::ParameterSet::*field;
};
constexpr ParameterKey kParameterKeys[] = {
    {"time_offset", &calib::ParameterSet::time_offset},
    {"extrinsic_rotation", &calib::ParameterSet::extrinsic_rotation},
    {"lever_arm", &calib::ParameterSet::lever_arm},
    {"gravity", &calib::ParameterSet::gravity},
    {"gyro_bias", &calib::ParameterSet::gyro_bias},
    {"accel_bias", &calib::ParameterSet::accel_bias},
};

/// Kalibr's IMU noise keys (imu.yaml; also our imu_noise block) and their fields.
struct NoiseKey {
  const char* name;
  std::optional<double> calib::ImuNoiseDensities::*field;
};
constexpr NoiseKey kNoiseKeys[] = {
    {"accelerometer_noise_density", &calib::ImuNoiseDensities::accelerometer_noise_density},
    {"accelerometer_random_walk", &calib::ImuNoiseDensities::accelerometer_random_walk},
    {"gyroscope_noise_density", &calib::ImuNoiseDensities::gyroscope_noise_density},
    {"gyroscope_random_walk", &calib::ImuNoiseDensities::gyroscope_random_walk},
    {"update_rate", &calib::ImuNoiseDensities::update_rate_hz},
};

template <typename Key, std::size_t N>
std::vector<const char*> keyNames(const Key (&keys)[N]) {
  std::vector<const char*> names;
  for (const Key& k : keys) names.push_back(k.name);
  return names;
}

/// Reads nodes of one file, every error with FILE:LINE of the node.
class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {}

  [[noreturn]] void fail(const Node& n, const std::string& message) const {
    const int line = n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
    if (line > 0) detail::failAt(path_, line, message);
    detail::failFile(path_, message);
  }

  double number(const Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + ": expected a number");
    double v = 0.0;
    const text::NumberStatus st = text::parseDouble(text::trim(n.Scalar()), v);
    if (st != text::NumberStatus::kOk)
      fail(n, what + ": " + text::describe(st) + ": " + text::quoted(n.Scalar()));
    return v;
  }

  double positive(const Node& n, const std::string& what) const {
    const double v = number(n, what);
    if (!(v > 0.0)) fail(n, what + ": must be positive, got " + detail::numberText(v));
    return v;
  }

  double nonNegative(const Node& n, const std::string& what) const {
    const double v = number(n, what);
    if (!(v >= 0.0))
      fail(n, what + ": a standard deviation cannot be negative, got " + detail::numberText(v));
    return v;
  }

  /// Seconds, exactly to the nanosecond (digit by digit).
  std::int64_t secondsNs(const Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + ": expected a number of seconds");
    std::int64_t t = 0;
    const text::NumberStatus st = text::parseSecondsToNs(text::trim(n.Scalar()), t);
    if (st != text::NumberStatus::kOk)
      fail(n, what + ": " + text::describe(st) + ": " + text::quoted(n.Scalar()));
    return t;
  }

  std::vector<double> numbers(const Node& n, std::size_t count, const std::string& what) const {
    if (!n.IsSequence() || n.size() != count)
      fail(n, what + ": expected a list of " + std::to_string(count) + " numbers" +
                  (n.IsSequence() ? ", got " + std::to_string(n.size()) : std::string()));
    std::vector<double> v;
    for (std::size_t i = 0; i < count; ++i)
      v.push_back(number(n[i], what + "[" + std::to_string(i) + "]"));
    return v;
  }

  Eigen::Vector3d vector3(const Node& n, const std::string& what) const {
    const std::vector<double> v = numbers(n, 3, what);
    return {v[0], v[1], v[2]};
  }

  Eigen::Vector3d stdDev3(const Node& n, const std::string& what) const {
    const Eigen::Vector3d v = vector3(n, what);
    for (int i = 0; i < 3; ++i)
      if (v[i] < 0.0)
        fail(n[i],
             what + ": a standard deviation cannot be negative, got " + detail::numberText(v[i]));
    return v;
  }

  Eigen::Quaterniond quaternionXyzw(const Node& n, const std::string& what) const {
    const std::vector<double> v = numbers(n, 4, what);
    return detail::checkedQuaternion(v[0], v[1], v[2], v[3], path_, n.Mark().line + 1);
  }

  bool boolean(const Node& n, const std::string& what) const {
    bool b = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, b))
      fail(n, what + ": expected true or false");
    return b;
  }

  std::string string(const Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + ": expected a string");
    return n.Scalar();
  }

  /// A map whose keys are all in `allowed`, none twice.
  void checkMap(const Node& n, const std::string& what,
                const std::vector<const char*>& allowed) const {
    if (!n.IsMap()) fail(n, what + ": expected a map of keys");
    std::set<std::string> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (!seen.insert(key).second) fail(it->first, what + ": key '" + key + "' appears twice");
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(it->first, "unknown key '" + key + "' in " + what + " (known: " + list + ")");
      }
    }
  }

  const std::string& path() const { return path_; }

 private:
  const std::string& path_;
};

/// A parameter-set map: only known keys, each a boolean.
void readParameterSet(const Reader& r, const Node& n, const std::string& what,
                      calib::ParameterSet* out) {
  r.checkMap(n, what, keyNames(kParameterKeys));
  for (const ParameterKey& k : kParameterKeys)
    if (const Node b = n[k.name]) out->*k.field = r.boolean(b, what + "." + k.name);
}

std::string loadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) detail::failFile(path, "cannot open the calibration file");
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) detail::failFile(path, "cannot read the calibration file");
  return std::move(text).str();
}

Node parseYaml(std::string_view text, const std::string& path) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    detail::failAt(path, e.mark.line + 1, "not valid YAML: " + e.msg);
  }
}

void readDqpose(const Reader& r, const Node& root, CalibrationFile* f) {
  r.checkMap(root, "the calibration",
             {"format", "version", "time_offset_s", "time_drift_ppm", "marker_T_imu",
              "gravity_world_m_s2", "gyro_bias_rad_s", "accel_bias_m_s2", "observable", "estimated",
              "std_source", "std_dev", "imu_noise", "notes"});
  Calibration& c = f->calibration;
  calib::ParameterSet& given = f->given;
  if (const Node n = root["format"]; n && r.string(n, "format") != kFormatName)
    r.fail(n,
           "format: expected '" + std::string(kFormatName) + "', got " + text::quoted(n.Scalar()));
  if (const Node n = root["version"]) {
    const double v = r.number(n, "version");
    if (v != kFormatVersion)
      r.fail(n, "version: this dqpose reads version " + std::to_string(kFormatVersion) + ", not " +
                    detail::numberText(v));
  }
  if (const Node n = root["time_offset_s"]) {
    c.time_offset_ns = r.secondsNs(n, "time_offset_s");
    given.time_offset = true;
  }
  if (const Node n = root["time_drift_ppm"]) c.time_drift = 1e-6 * r.number(n, "time_drift_ppm");
  if (const Node n = root["std_source"]) c.std_source = r.string(n, "std_source");
  if (const Node n = root["marker_T_imu"]) {
    r.checkMap(n, "marker_T_imu", {"translation_m", "rotation_xyzw"});
    if (const Node t = n["translation_m"]) {
      c.marker_p_imu = r.vector3(t, "marker_T_imu.translation_m");
      given.lever_arm = true;
    }
    if (const Node q = n["rotation_xyzw"]) {
      c.marker_R_imu = r.quaternionXyzw(q, "marker_T_imu.rotation_xyzw");
      given.extrinsic_rotation = true;
    }
  }
  if (const Node n = root["gravity_world_m_s2"]) {
    c.gravity_world = r.vector3(n, "gravity_world_m_s2");
    if (!(c.gravity_world.norm() > 0.0))
      r.fail(n, "gravity_world_m_s2: the gravity vector cannot be zero");
    given.gravity = true;
  }
  if (const Node n = root["gyro_bias_rad_s"]) {
    c.gyro_bias = r.vector3(n, "gyro_bias_rad_s");
    given.gyro_bias = true;
  }
  if (const Node n = root["accel_bias_m_s2"]) {
    c.accel_bias = r.vector3(n, "accel_bias_m_s2");
    given.accel_bias = true;
  }
  if (const Node n = root["observable"]) readParameterSet(r, n, "observable", &c.observable);
  if (const Node n = root["estimated"]) readParameterSet(r, n, "estimated", &c.estimated);
  if (const Node n = root["std_dev"]) {
    r.checkMap(n, "std_dev",
               {"time_offset_s", "time_drift_ppm", "marker_T_imu", "gravity_world_m_s2",
                "gravity_direction_rad", "gyro_bias_rad_s", "accel_bias_m_s2"});
    calib::CalibrationStdDev& s = c.std_dev;
    if (const Node v = n["time_offset_s"])
      s.time_offset_s = r.nonNegative(v, "std_dev.time_offset_s");
    if (const Node v = n["time_drift_ppm"])
      s.time_drift = 1e-6 * r.nonNegative(v, "std_dev.time_drift_ppm");
    if (const Node m = n["marker_T_imu"]) {
      r.checkMap(m, "std_dev.marker_T_imu", {"translation_m", "rotation_rad"});
      if (const Node v = m["translation_m"])
        s.translation_m = r.stdDev3(v, "std_dev.marker_T_imu.translation_m");
      if (const Node v = m["rotation_rad"])
        s.rotation_rad = r.stdDev3(v, "std_dev.marker_T_imu.rotation_rad");
    }
    if (const Node v = n["gravity_world_m_s2"])
      s.gravity_m_s2 = r.stdDev3(v, "std_dev.gravity_world_m_s2");
    if (const Node v = n["gravity_direction_rad"])
      s.gravity_direction_rad = r.nonNegative(v, "std_dev.gravity_direction_rad");
    if (const Node v = n["gyro_bias_rad_s"])
      s.gyro_bias_rad_s = r.stdDev3(v, "std_dev.gyro_bias_rad_s");
    if (const Node v = n["accel_bias_m_s2"])
      s.accel_bias_m_s2 = r.stdDev3(v, "std_dev.accel_bias_m_s2");
  }
  if (const Node n = root["imu_noise"]) r.checkMap(n, "imu_noise", keyNames(kNoiseKeys));
  if (const Node n = root["notes"]) {
    if (!n.IsSequence()) r.fail(n, "notes: expected a list of strings");
    for (std::size_t i = 0; i < n.size(); ++i)
      c.notes.push_back(r.string(n[i], "notes[" + std::to_string(i) + "]"));
  }
}

/// Kalibr's IMU noise keys in `n` (a map); true if any was there.
bool readImuNoise(const Reader& r, const Node& n, calib::ImuNoiseDensities* noise) {
  bool any = false;
  for (const NoiseKey& k : kNoiseKeys) {
    if (const Node v = n[k.name]) {
      noise->*k.field = r.positive(v, k.name);
      any = true;
    }
  }
  return any;
}

void readKalibrCamchain(const Reader& r, const Node& root, const CalibrationReadOptions& o,
                        CalibrationFile* f) {
  const Node cam = root[o.camera];
  if (!cam) {
    std::string list;
    for (auto it = root.begin(); it != root.end(); ++it) {
      const Node value = it->second;
      if (value.IsMap() && value["T_cam_imu"])
        list += (list.empty() ? "" : ", ") + it->first.Scalar();
    }
    r.fail(root,
           "camchain has no camera '" + o.camera + "' (cameras with T_cam_imu: " + list + ")");
  }
  if (!cam.IsMap()) r.fail(cam, o.camera + ": expected a map of keys");
  const Node T = cam["T_cam_imu"];
  if (!T)
    r.fail(cam, o.camera +
                    " has no T_cam_imu: a camera-only camchain (kalibr_calibrate_cameras); the IMU "
                    "extrinsic "
                    "is in the camchain-imucam.yaml of kalibr_calibrate_imu_camera");
  if (!T.IsSequence() || T.size() != 4)
    r.fail(T, o.camera + ".T_cam_imu: expected 4 rows of 4 numbers");
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i) {
    const std::vector<double> row = r.numbers(T[static_cast<std::size_t>(i)], 4,
                                              o.camera + ".T_cam_imu[" + std::to_string(i) + "]");
    for (int j = 0; j < 4; ++j) m(i, j) = row[static_cast<std::size_t>(j)];
  }
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > kOrthonormalTolerance)
    r.fail(T[3], o.camera + ".T_cam_imu: the last row must be [0, 0, 0, 1]");
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (!(off <= kOrthonormalTolerance))
    r.fail(T, o.camera + ".T_cam_imu: the rotation block is not orthonormal: ||R^T R - I|| = " +
                  detail::numberText(off) + " (accepted up to " +
                  detail::numberText(kOrthonormalTolerance) + ")");
  if (R.determinant() <= 0.0)
    r.fail(T, o.camera + ".T_cam_imu: the rotation block is a reflection (det < 0)");
  const Eigen::Quaterniond q(R);
  f->calibration.marker_R_imu = q.normalized();
  f->calibration.marker_p_imu = m.topRightCorner<3, 1>();
  f->given.extrinsic_rotation = f->given.lever_arm = true;
  if (const Node s = cam["timeshift_cam_imu"]) {
    f->calibration.time_offset_ns = r.secondsNs(s, o.camera + ".timeshift_cam_imu");
    f->given.time_offset = true;
  }
}

void readMocap2gt(const Reader& r, const Node& root, const CalibrationReadOptions& o,
                  CalibrationFile* f) {
  Calibration& c = f->calibration;
  if (const Node n = root["p_MI"]) {
    c.marker_p_imu = r.vector3(n, "p_MI");
    f->given.lever_arm = true;
  }
  if (const Node n = root["q_MI"]) {
    c.marker_R_imu = r.quaternionXyzw(n, "q_MI");
    f->given.extrinsic_rotation = true;
  }
  if (const Node n = root["toff_MI"]) {
    c.time_offset_ns = r.secondsNs(n, "toff_MI");
    f->given.time_offset = true;
  }
  if (const Node n = root["q_WG"]) {
    double G = o.gravity_magnitude;
    if (const Node g = root["gravity_magnitude"]) G = r.positive(g, "gravity_magnitude");
    c.gravity_world = r.quaternionXyzw(n, "q_WG") * Eigen::Vector3d(0.0, 0.0, -G);
    f->given.gravity = true;
  }
}

bool isKalibrCamchain(const Node& root) {
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.Scalar();
    const Node value = it->second;
    if (key.size() > 3 && key.compare(0, 3, "cam") == 0 && value.IsMap() &&
        (value["T_cam_imu"] || value["camera_model"]))
      return true;
  }
  return false;
}

void appendNumber(std::string& out, double v) { text::appendShortest(out, v); }

std::string list(const double* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) {
    if (i > 0) s += ", ";
    appendNumber(s, v[i]);
  }
  return s + "]";
}
std::string list(const Eigen::Vector3d& v) { return list(v.data(), 3); }
std::string number(double v) {
  std::string s;
  appendNumber(s, v);
  return s;
}
/// {time_offset: true, extrinsic_rotation: false, ...} in the table's order.
std::string parameterSetText(const calib::ParameterSet& v) {
  std::string s = "{";
  for (const ParameterKey& k : kParameterKeys)
    s += std::string(s.size() > 1 ? ", " : "") + k.name + ": " + (v.*k.field ? "true" : "false");
  return s + "}";
}

/// A YAML double-quoted scalar.
std::string quote(const std::string& s) {
  std::string q = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      q += '\\';
      q += ch;
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      q += buf;
    } else {
      q += ch;
    }
  }
  return q + "\"";
}

/// A YAML node of our own output as JSON: plain scalars that parse as numbers or booleans
/// become those, quoted ones (tag "!") stay strings.
nlohmann::json toJson(const Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (auto it = n.begin(); it != n.end(); ++it) j[it->first.Scalar()] = toJson(it->second);
    return j;
  }
  if (n.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (std::size_t i = 0; i < n.size(); ++i) j.push_back(toJson(n[i]));
    return j;
  }
  const std::string& s = n.Scalar();
  if (n.Tag() != "!") {
    if (s == "true" || s == "false") return s == "true";
    double v = 0.0;
    if (text::parseDouble(s, v) == text::NumberStatus::kOk) {
      std::int64_t i = 0;
      if (text::parseInt64(s, i) == text::NumberStatus::kOk) return i;
      return v;
    }
  }
  return s;
}

}  // namespace

CalibrationFile readCalibrationFile(const std::string& path,
                                    const CalibrationReadOptions& options) {
  return readCalibrationText(loadText(path), path, options);
}

CalibrationFile readCalibrationText(std::string_view text, const std::string& path,
                                    const CalibrationReadOptions& options) {
  const Node root = parseYaml(text, path);
  const Reader r(path);
  if (!root || root.IsNull()) detail::failFile(path, "the calibration file is empty");
  if (!root.IsMap()) r.fail(root, "expected a map of calibration keys at the top level");
  CalibrationFile f;
  f.path = path;
  f.calibration.gravity_world = Eigen::Vector3d(0.0, 0.0, -options.gravity_magnitude);
  const Node imu0 = root["imu0"];
  // MoCap2GT's configs have an imu_noise LIST: only our imu_noise MAP counts as ours.
  if (root["format"] || root["time_offset_s"] || root["marker_T_imu"] ||
      root["gravity_world_m_s2"] || root["gyro_bias_rad_s"] || root["accel_bias_m_s2"] ||
      root["std_dev"] || (root["imu_noise"] && root["imu_noise"].IsMap())) {
    f.kind = CalibrationFileKind::kDqpose;
    readDqpose(r, root, &f);
    if (const Node n = root["imu_noise"]) readImuNoise(r, n, &f.calibration.imu_noise);
  } else if (isKalibrCamchain(root)) {
    f.kind = CalibrationFileKind::kKalibrCamchain;
    readKalibrCamchain(r, root, options, &f);
  } else if (root["p_MI"] || root["q_MI"] || root["q_WG"] || root["toff_MI"]) {
    f.kind = CalibrationFileKind::kMocap2gt;
    readMocap2gt(r, root, options, &f);
  } else if (readImuNoise(r, root, &f.calibration.imu_noise) ||
             (imu0 && imu0.IsMap() && readImuNoise(r, imu0, &f.calibration.imu_noise))) {
    f.kind = CalibrationFileKind::kKalibrImu;
  } else {
    r.fail(
        root,
        "not a calibration file: expected dqpose keys (time_offset_s, marker_T_imu, ...), a Kalibr "
        "imu.yaml (accelerometer_noise_density, ...), a Kalibr camchain (cam0: T_cam_imu) or "
        "MoCap2GT keys "
        "(p_MI, q_MI, q_WG, toff_MI)");
  }
  return f;
}

void mergeCalibration(const CalibrationFile& file, calib::Calibration* into) {
  const Calibration& c = file.calibration;
  const calib::ParameterSet& g = file.given;
  if (g.time_offset) into->time_offset_ns = c.time_offset_ns;
  if (c.time_drift) into->time_drift = c.time_drift;
  if (g.extrinsic_rotation) into->marker_R_imu = c.marker_R_imu;
  if (g.lever_arm) into->marker_p_imu = c.marker_p_imu;
  if (g.gravity) into->gravity_world = c.gravity_world;
  if (g.gyro_bias) into->gyro_bias = c.gyro_bias;
  if (g.accel_bias) into->accel_bias = c.accel_bias;
  for (const NoiseKey& k : kNoiseKeys)
    if (c.imu_noise.*k.field) into->imu_noise.*k.field = c.imu_noise.*k.field;
}

std::string formatCalibrationYaml(const calib::Calibration& c) {
  const calib::CalibrationStdDev& sd = c.std_dev;
  const auto finite = [](const Eigen::VectorXd& v) { return v.allFinite(); };
  const auto finiteOpt = [](const auto& v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::optional<double>>)
      return !v || std::isfinite(*v);
    else
      return !v || v->allFinite();
  };
  if (!finite(c.marker_p_imu) || !finite(c.marker_R_imu.coeffs()) || !finite(c.gravity_world) ||
      !finite(c.gyro_bias) || !finite(c.accel_bias) || !finiteOpt(sd.time_offset_s) ||
      !finiteOpt(sd.rotation_rad) || !finiteOpt(c.time_drift) || !finiteOpt(sd.time_drift) ||
      !finiteOpt(sd.translation_m) || !finiteOpt(sd.gravity_m_s2) ||
      !finiteOpt(sd.gravity_direction_rad) || !finiteOpt(sd.gyro_bias_rad_s) ||
      !finiteOpt(sd.accel_bias_m_s2))
    throw std::runtime_error("the calibration has a NaN or Inf value; nothing written");
  std::string y;
  y += "# dqpose calibration: t_imu = t_pose + time_offset_s; p_marker = R p_imu + t (W_T_I = "
       "W_T_M marker_T_imu);\n";
  y += "# gravity_world_m_s2 is g in the pose world frame; biases: w_meas = R^T w_marker + b_g, "
       "f_meas = f + b_a.\n";
  y += std::string("format: ") + kFormatName + "\n";
  y += "version: " + std::to_string(kFormatVersion) + "\n";
  y += "time_offset_s: " + formatTimestamp(c.time_offset_ns) + "\n";
  if (c.time_drift)
    y += "time_drift_ppm: " + number(1e6 * *c.time_drift) +
         "  # t_imu = t_pose + offset + drift (t_pose - t_first_pose)\n";
  const Eigen::Quaterniond& q = c.marker_R_imu;
  const double xyzw[4] = {q.x(), q.y(), q.z(), q.w()};
  y += "marker_T_imu:\n";
  y += "  translation_m: " + list(c.marker_p_imu) + "\n";
  y += "  rotation_xyzw: " + list(xyzw, 4) + "\n";
  y += "gravity_world_m_s2: " + list(c.gravity_world) + "\n";
  y += "gyro_bias_rad_s: " + list(c.gyro_bias) + "\n";
  y += "accel_bias_m_s2: " + list(c.accel_bias) + "\n";
  y += "observable: " + parameterSetText(c.observable) + "\n";
  y += "estimated: " + parameterSetText(c.estimated) + "\n";
  std::string block;
  if (sd.time_offset_s) block += "  time_offset_s: " + number(*sd.time_offset_s) + "\n";
  if (sd.time_drift) block += "  time_drift_ppm: " + number(1e6 * *sd.time_drift) + "\n";
  if (sd.translation_m || sd.rotation_rad) {
    block += "  marker_T_imu:\n";
    if (sd.translation_m) block += "    translation_m: " + list(*sd.translation_m) + "\n";
    if (sd.rotation_rad) block += "    rotation_rad: " + list(*sd.rotation_rad) + "\n";
  }
  if (sd.gravity_m_s2) block += "  gravity_world_m_s2: " + list(*sd.gravity_m_s2) + "\n";
  if (sd.gravity_direction_rad)
    block += "  gravity_direction_rad: " + number(*sd.gravity_direction_rad) + "\n";
  if (sd.gyro_bias_rad_s) block += "  gyro_bias_rad_s: " + list(*sd.gyro_bias_rad_s) + "\n";
  if (sd.accel_bias_m_s2) block += "  accel_bias_m_s2: " + list(*sd.accel_bias_m_s2) + "\n";
  if (!c.std_source.empty()) y += "std_source: " + c.std_source + "\n";
  if (!block.empty()) y += "std_dev:  # 1-sigma of each estimate\n" + block;
  if (!c.imu_noise.empty()) {
    y += "imu_noise:  # continuous densities, Kalibr imu.yaml names and units\n";
    for (const NoiseKey& k : kNoiseKeys)
      if (const std::optional<double>& v = c.imu_noise.*k.field)
        y += std::string("  ") + k.name + ": " + number(*v) + "\n";
  }
  if (!c.notes.empty()) {
    y += "notes:\n";
    for (const std::string& note : c.notes) y += "  - " + quote(note) + "\n";
  }
  return y;
}

nlohmann::json calibrationJson(const calib::Calibration& calibration) {
  nlohmann::json j = toJson(YAML::Load(formatCalibrationYaml(calibration)));
  j["time_offset_ns"] = calibration.time_offset_ns;
  return j;
}

void writeCalibrationFile(const std::string& path, const calib::Calibration& calibration) {
  writeOutputFile(path, formatCalibrationYaml(calibration));
}

}  // namespace dqpose::fusion
