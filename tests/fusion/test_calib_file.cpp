// Calibration files (fusion/io/calibration_file.h): our YAML round trip (bit-exact), Kalibr
// imu.yaml and camchain, MoCap2GT, merging, and bad files refused with FILE:LINE.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "dq/exp_log.h"
#include "fusion/calib_testing.h"
#include "fusion/input_error_testing.h"
#include "fusion/io/calibration_file.h"
#include "fusion/io/output_file.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using fusion::CalibrationFile;
using fusion::CalibrationFileKind;
using fusion::readCalibrationFile;
using fusion::calib::Calibration;
using test::inputErrorMessage;

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

Calibration fullCalibration() {
  Calibration c;
  c.time_offset_ns = 1'034'771'506'637'179;
  c.marker_R_imu = dq::quatExp(Eigen::Vector3d(0.3, -2.1, 0.9));
  c.marker_p_imu = Eigen::Vector3d(-0.007117477, 0.044528666, -0.048920956);
  c.gravity_world = Eigen::Vector3d(-0.0126, -0.0727, -9.7997);
  c.gyro_bias = Eigen::Vector3d(-0.00283, 0.00296, -0.00521);
  c.accel_bias = Eigen::Vector3d(0.1 / 3.0, 1e-17, -0.0706);
  c.observable = {true, true, false, true, true, false};
  c.estimated = {true, true, true, true, false, true};
  c.std_dev.time_offset_s = 8.2e-5;
  c.std_dev.rotation_rad = Eigen::Vector3d(4e-4, 1.1e-3, 1e-3);
  c.std_dev.translation_m = Eigen::Vector3d(3.6e-4, 3.1e-4, 2.8e-4);
  c.std_dev.gravity_m_s2 = Eigen::Vector3d(1e-3, 2e-3, 0.0);
  c.std_dev.gravity_direction_rad = 3.3e-4;
  c.std_dev.gyro_bias_rad_s = Eigen::Vector3d(1e-5, 2e-5, 3e-5);
  c.std_dev.accel_bias_m_s2 = Eigen::Vector3d(1e-3, 2e-3, 3e-3);
  c.imu_noise.accelerometer_noise_density = 2.0688e-2;
  c.imu_noise.gyroscope_random_walk = 1.1771e-5;
  c.imu_noise.update_rate_hz = 200.0;
  c.notes = {"lever arm not observable: its std would be 12 mm (bound 10 mm)",
             "quotes \" and \\ and: # colons"};
  return c;
}

void expectSame(const Calibration& a, const Calibration& b) {
  test::calib::expectSameValues(a, b);
  EXPECT_EQ(a.observable, b.observable);
  EXPECT_EQ(a.estimated, b.estimated);
  EXPECT_EQ(a.std_dev.time_offset_s, b.std_dev.time_offset_s);
  EXPECT_EQ(a.std_dev.rotation_rad, b.std_dev.rotation_rad);
  EXPECT_EQ(a.std_dev.translation_m, b.std_dev.translation_m);
  EXPECT_EQ(a.std_dev.gravity_m_s2, b.std_dev.gravity_m_s2);
  EXPECT_EQ(a.std_dev.gravity_direction_rad, b.std_dev.gravity_direction_rad);
  EXPECT_EQ(a.std_dev.gyro_bias_rad_s, b.std_dev.gyro_bias_rad_s);
  EXPECT_EQ(a.std_dev.accel_bias_m_s2, b.std_dev.accel_bias_m_s2);
  EXPECT_EQ(a.imu_noise.accelerometer_noise_density, b.imu_noise.accelerometer_noise_density);
  EXPECT_EQ(a.imu_noise.accelerometer_random_walk, b.imu_noise.accelerometer_random_walk);
  EXPECT_EQ(a.imu_noise.gyroscope_noise_density, b.imu_noise.gyroscope_noise_density);
  EXPECT_EQ(a.imu_noise.gyroscope_random_walk, b.imu_noise.gyroscope_random_walk);
  EXPECT_EQ(a.imu_noise.update_rate_hz, b.imu_noise.update_rate_hz);
  EXPECT_EQ(a.notes, b.notes);
}

TEST(CalibFile, RoundTripIsExact) {
  const test::ScratchDir dir;
  const std::string path = dir.file("calib.yaml");
  for (const Eigen::Vector3d& phi :
       {Eigen::Vector3d::Zero().eval(), Eigen::Vector3d(1e-8, -1e-8, 2e-8),
        Eigen::Vector3d(0.0, 0.0, M_PI - 1e-9), Eigen::Vector3d(0.3, -2.1, 0.9)}) {
    Calibration c = fullCalibration();
    c.marker_R_imu = dq::quatExp(phi);
    fusion::writeCalibrationFile(path, c);
    const CalibrationFile f = readCalibrationFile(path);
    EXPECT_EQ(f.kind, CalibrationFileKind::kDqpose);
    expectSame(f.calibration, c);
    EXPECT_EQ(f.given, fusion::calib::ParameterSet::all());
  }
  // Negative and epoch-sized offsets survive to the nanosecond; -q reads as the same rotation.
  Calibration c = fullCalibration();
  c.time_offset_ns = -1'403'636'580'838'555'647;
  c.marker_R_imu.coeffs() *= -1.0;
  fusion::writeCalibrationFile(path, c);
  expectSame(readCalibrationFile(path).calibration, c);
}

TEST(CalibFile, WrittenTextHasTheContractKeys) {
  const std::string y = fusion::formatCalibrationYaml(fullCalibration());
  for (const char* key :
       {"time_offset_s: 1034771.506637179\n", "marker_T_imu:\n  translation_m: [",
        "  rotation_xyzw: [", "gravity_world_m_s2: [", "gyro_bias_rad_s: [", "accel_bias_m_s2: [",
        "observable: {time_offset: true, extrinsic_rotation: true, lever_arm: false, gravity: "
        "true, gyro_bias: true, "
        "accel_bias: false}",
        "std_dev:", "  time_offset_s: 8.2e-05",
        "imu_noise:", "accelerometer_noise_density: 0.020688"})
    EXPECT_TRUE(has(y, key)) << key << "\n" << y;
  Calibration bad = fullCalibration();
  bad.marker_p_imu.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fusion::formatCalibrationYaml(bad), std::runtime_error);
  bad = fullCalibration();
  bad.std_dev.gyro_bias_rad_s->y() =
      std::numeric_limits<double>::infinity();  // an undetermined std
  EXPECT_THROW(fusion::formatCalibrationYaml(bad), std::runtime_error);
  bad = fullCalibration();
  bad.std_dev.time_offset_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW(fusion::formatCalibrationYaml(bad), std::runtime_error);
}

TEST(CalibFile, JsonHasTheSameKeysAndValues) {
  const Calibration c = fullCalibration();
  const nlohmann::json j = fusion::calibrationJson(c);
  EXPECT_EQ(j.at("format"), "dqpose-calibration");
  EXPECT_EQ(j.at("time_offset_ns").get<std::int64_t>(), c.time_offset_ns);
  EXPECT_DOUBLE_EQ(j.at("time_offset_s").get<double>(), 1034771.506637179);
  EXPECT_EQ(j.at("marker_T_imu").at("translation_m").at(1).get<double>(), c.marker_p_imu.y());
  EXPECT_EQ(j.at("marker_T_imu").at("rotation_xyzw").at(3).get<double>(), c.marker_R_imu.w());
  EXPECT_EQ(j.at("gravity_world_m_s2").at(2).get<double>(), c.gravity_world.z());
  EXPECT_EQ(j.at("accel_bias_m_s2").at(1).get<double>(), 1e-17);
  EXPECT_EQ(j.at("observable").at("lever_arm"), false);
  EXPECT_EQ(j.at("observable").at("gravity"), true);
  EXPECT_EQ(j.at("estimated").at("gyro_bias"), false);
  EXPECT_EQ(j.at("std_dev").at("marker_T_imu").at("rotation_rad").at(1).get<double>(), 1.1e-3);
  EXPECT_EQ(j.at("std_dev").at("time_offset_s").get<double>(), 8.2e-5);
  EXPECT_EQ(j.at("imu_noise").at("update_rate").get<double>(), 200.0);
  EXPECT_EQ(j.at("notes").at(1).get<std::string>(), c.notes[1]);
  Calibration t = c;
  t.notes = {"true", "12"};  // strings that look like a boolean and a number stay strings
  const nlohmann::json k = fusion::calibrationJson(t);
  EXPECT_EQ(k.at("notes").at(0), "true");
  EXPECT_EQ(k.at("notes").at(1), "12");
}

TEST(CalibFile, PartialFileGivesOnlyWhatItHas) {
  const test::ScratchDir dir;
  const CalibrationFile f = readCalibrationFile(dir.write(
      "c.yaml", "time_offset_s: -0.0000000015\nmarker_T_imu:\n  translation_m: [1, 2, 3]\n"));
  EXPECT_EQ(f.calibration.time_offset_ns, -2);  // halves round away from zero
  EXPECT_EQ(f.calibration.marker_p_imu, Eigen::Vector3d(1, 2, 3));
  fusion::calib::ParameterSet want;
  want.time_offset = want.lever_arm = true;
  EXPECT_EQ(f.given, want);
  Calibration into = fullCalibration();
  const Calibration before = into;
  fusion::mergeCalibration(f, &into);
  EXPECT_EQ(into.time_offset_ns, -2);
  EXPECT_EQ(into.marker_p_imu, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(into.marker_R_imu.coeffs(), before.marker_R_imu.coeffs());
  EXPECT_EQ(into.gravity_world, before.gravity_world);
}

TEST(CalibFile, KalibrImuYaml) {
  const test::ScratchDir dir;
  // Kalibr's imu.yaml as its wiki shows it, and the imu0 block of an imu-camchain result.
  const std::string flat =
      "#Accelerometers\naccelerometer_noise_density: 1.86e-03   #Noise density (continuous-time)\n"
      "accelerometer_random_walk:   4.33e-04   #Bias random walk\n\n#Gyroscopes\n"
      "gyroscope_noise_density:     1.87e-04   #Noise density (continuous-time)\n"
      "gyroscope_random_walk:       2.66e-05   #Bias random walk\n\n"
      "rostopic:                    /imu0      #the IMU ROS topic\n"
      "update_rate:                 200.0      #Hz (for discretization of the values above)\n";
  const std::string nested =
      "imu0:\n  T_i_b:\n  - [1.0, 0.0, 0.0, 0.0]\n  - [0.0, 1.0, 0.0, 0.0]\n  - [0.0, 0.0, 1.0, "
      "0.0]\n"
      "  - [0.0, 0.0, 0.0, 1.0]\n  accelerometer_noise_density: 0.00186\n  "
      "accelerometer_random_walk: 0.000433\n"
      "  gyroscope_noise_density: 0.000187\n  gyroscope_random_walk: 2.66e-05\n  model: "
      "calibrated\n"
      "  rostopic: /imu0\n  time_offset: 0.0\n  update_rate: 200.0\n";
  for (const std::string& text : {flat, nested}) {
    const CalibrationFile f = readCalibrationFile(dir.write("imu.yaml", text));
    EXPECT_EQ(f.kind, CalibrationFileKind::kKalibrImu);
    const fusion::calib::ImuNoiseDensities& n = f.calibration.imu_noise;
    EXPECT_EQ(n.accelerometer_noise_density, 1.86e-3);
    EXPECT_EQ(n.accelerometer_random_walk, 4.33e-4);
    EXPECT_EQ(n.gyroscope_noise_density, 1.87e-4);
    EXPECT_EQ(n.gyroscope_random_walk, 2.66e-5);
    EXPECT_EQ(n.update_rate_hz, 200.0);
    EXPECT_EQ(f.given, fusion::calib::ParameterSet{});
  }
}

TEST(CalibFile, KalibrCamchainMapsTCamImuAndTheTimeshift) {
  const test::ScratchDir dir;
  // EuRoC's camchain-imucam (cam0 of the V1 sequences, Kalibr's own example values).
  const std::string text =
      "cam0:\n  T_cam_imu:\n"
      "  - [0.0148655429818, 0.999557249008, -0.0257744366974, 0.0652229095355]\n"
      "  - [-0.999880929698, 0.0149672133247, 0.00375618835797, -0.0207063854198]\n"
      "  - [0.00414029679422, 0.025715529948, 0.999660727178, -0.0080547204005]\n"
      "  - [0.0, 0.0, 0.0, 1.0]\n  camera_model: pinhole\n  intrinsics: [458.654, 457.296, "
      "367.215, 248.375]\n"
      "  timeshift_cam_imu: -8.121e-05\n  rostopic: /cam0/image_raw\n"
      "cam1:\n  T_cam_imu:\n  - [1, 0, 0, 0.1]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, "
      "1]\n"
      "  timeshift_cam_imu: 0.25\n";
  const std::string path = dir.write("camchain-imucam.yaml", text);
  const CalibrationFile f = readCalibrationFile(path);
  EXPECT_EQ(f.kind, CalibrationFileKind::kKalibrCamchain);
  EXPECT_EQ(f.calibration.time_offset_ns, -81'210);
  EXPECT_EQ(f.calibration.marker_p_imu,
            Eigen::Vector3d(0.0652229095355, -0.0207063854198, -0.0080547204005));
  Eigen::Matrix3d R;
  R << 0.0148655429818, 0.999557249008, -0.0257744366974, -0.999880929698, 0.0149672133247,
      0.00375618835797, 0.00414029679422, 0.025715529948, 0.999660727178;
  EXPECT_LT((f.calibration.marker_R_imu.toRotationMatrix() - R).norm(), 1e-9);
  // p_cam = T_cam_imu p_imu: the IMU origin lands on the translation column.
  EXPECT_LT((f.calibration.marker_R_imu * Eigen::Vector3d::Zero() + f.calibration.marker_p_imu -
             Eigen::Vector3d(0.0652229095355, -0.0207063854198, -0.0080547204005))
                .norm(),
            1e-15);
  EXPECT_TRUE(f.given.time_offset && f.given.extrinsic_rotation && f.given.lever_arm);
  EXPECT_FALSE(f.given.gravity);
  fusion::CalibrationReadOptions o;
  o.camera = "cam1";
  const CalibrationFile g = readCalibrationFile(path, o);
  EXPECT_EQ(g.calibration.time_offset_ns, 250'000'000);
  EXPECT_EQ(g.calibration.marker_p_imu, Eigen::Vector3d(0.1, 0, 0));
  o.camera = "cam7";
  const std::string m = inputErrorMessage([&] { readCalibrationFile(path, o); });
  EXPECT_TRUE(
      has(m, path + ":1: camchain has no camera 'cam7' (cameras with T_cam_imu: cam0, cam1)"))
      << m;
}

TEST(CalibFile, Mocap2gtCalibrationAndSimulatorConfig) {
  const std::string real = test::testDataDir() + "/mocap2gt/real/mocap2gt_calib.yaml";
  const CalibrationFile f = readCalibrationFile(real);
  EXPECT_EQ(f.kind, CalibrationFileKind::kMocap2gt);
  EXPECT_EQ(f.calibration.time_offset_ns, 1'034'771'506'637'179);
  EXPECT_EQ(f.calibration.marker_p_imu, Eigen::Vector3d(-0.007117477, 0.044528666, -0.048920956));
  EXPECT_NEAR(f.calibration.marker_R_imu.x(), 0.579779597, 1e-8);
  EXPECT_NEAR(f.calibration.marker_R_imu.w(), -0.540922499, 1e-8);
  EXPECT_NEAR(f.calibration.gravity_world.norm(), 9.81, 1e-12);
  EXPECT_LT(f.calibration.gravity_world.z(), -9.8);
  EXPECT_EQ(f.given.accel_bias || f.given.gyro_bias, false);
  fusion::CalibrationReadOptions o;
  o.gravity_magnitude = 9.8;
  EXPECT_NEAR(readCalibrationFile(real, o).calibration.gravity_world.norm(), 9.8, 1e-12);
  const CalibrationFile sim =
      readCalibrationFile(test::testDataDir() + "/mocap2gt/simulated/simulator_config.yaml");
  EXPECT_EQ(sim.kind, CalibrationFileKind::kMocap2gt);
  EXPECT_EQ(sim.calibration.time_offset_ns, 3'000'000);
  EXPECT_EQ(sim.calibration.marker_p_imu, Eigen::Vector3d(0.1, 0.05, 0.15));
}

struct BadCase {
  const char* name;
  const char* text;
  const char* expected;  // after "PATH:"
};

TEST(CalibFile, BadFilesAreRefusedWithFileAndLine) {
  const test::ScratchDir dir;
  const BadCase cases[] = {
      {"empty", "", " the calibration file is empty"},
      {"comments", "# nothing here\n", " the calibration file is empty"},
      {"not yaml", "time_offset_s: [1, 2\n", "2: not valid YAML: "},
      {"list root", "- 1\n- 2\n", "1: expected a map of calibration keys at the top level"},
      {"unknown key", "time_offset_s: 1\ntime_ofset_s: 2\n",
       "2: unknown key 'time_ofset_s' in the calibration"},
      {"duplicate", "time_offset_s: 1\n\ntime_offset_s: 2\n",
       "3: the calibration: key 'time_offset_s' appears twice"},
      {"nan", "time_offset_s: 1\ngyro_bias_rad_s: [0, .nan, 0]\n",
       "2: gyro_bias_rad_s[1]: not a number: '.nan'"},
      {"text", "time_offset_s: soon\n", "1: time_offset_s: not a number: 'soon'"},
      {"short list", "marker_T_imu:\n  translation_m: [1, 2]\n",
       "2: marker_T_imu.translation_m: expected a list of 3 numbers, got 2"},
      {"zero quaternion", "marker_T_imu:\n  rotation_xyzw: [0, 0, 0, 0]\n",
       "2: quaternion is zero"},
      {"far quaternion", "marker_T_imu:\n  rotation_xyzw: [0, 0, 0, 1.5]\n",
       "2: quaternion norm 1.5 is outside [0.9, 1.1]"},
      {"bool", "time_offset_s: 0\nobservable: {time_offset: maybe}\n",
       "2: observable.time_offset: expected true or false"},
      {"negative std", "time_offset_s: 0\nstd_dev:\n  time_offset_s: -1e-3\n",
       "3: std_dev.time_offset_s: a standard deviation cannot be negative"},
      {"zero gravity", "gravity_world_m_s2: [0, 0, 0]\n",
       "1: gravity_world_m_s2: the gravity vector cannot be zero"},
      {"format", "format: kalibr\ntime_offset_s: 0\n", "1: format: expected 'dqpose-calibration'"},
      {"version", "format: dqpose-calibration\nversion: 2\n",
       "2: version: this dqpose reads version 1, not 2"},
      {"noise", "imu_noise:\n  gyroscope_noise_density: -1\n",
       "2: gyroscope_noise_density: must be positive"},
      {"kalibr noise", "accelerometer_noise_density: 0\n",
       "1: accelerometer_noise_density: must be positive"},
      {"nothing known", "rostopic: /imu0\n", "1: not a calibration file: expected dqpose keys"},
      {"no T_cam_imu", "cam0:\n  camera_model: pinhole\n", "2: cam0 has no T_cam_imu"},
      {"T rows", "cam0:\n  T_cam_imu:\n  - [1, 0, 0, 0]\n",
       "3: cam0.T_cam_imu: expected 4 rows of 4 numbers"},
      {"T skew",
       "cam0:\n  T_cam_imu:\n  - [1, 0.1, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, "
       "1]\n",
       "3: cam0.T_cam_imu: the rotation block is not orthonormal"},
      {"T mirror",
       "cam0:\n  T_cam_imu:\n  - [-1, 0, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, "
       "1]\n",
       "3: cam0.T_cam_imu: the rotation block is a reflection"},
      {"T last row",
       "cam0:\n  T_cam_imu:\n  - [1, 0, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 1, "
       "1]\n",
       "6: cam0.T_cam_imu: the last row must be [0, 0, 0, 1]"},
      {"mocap2gt", "p_MI: [1, 2, x]\n", "1: p_MI[2]: not a number: 'x'"},
  };
  for (const BadCase& c : cases) {
    const std::string path = dir.write("bad.yaml", c.text);
    const std::string m = inputErrorMessage([&] { readCalibrationFile(path); });
    EXPECT_TRUE(has(m, path + ":" + c.expected)) << c.name << ": " << m;
  }
  const std::string missing = dir.file("missing.yaml");
  EXPECT_TRUE(
      has(inputErrorMessage([&] { readCalibrationFile(missing); }), missing + ": cannot open"));
}

TEST(CalibFile, UnwritableTargetLeavesNothing) {
  const test::ScratchDir dir;
  const std::string target = dir.file("no/such/folder/calib.yaml");
  std::string m;
  try {
    fusion::writeCalibrationFile(target, fullCalibration());
  } catch (const fusion::OutputError& e) {  // the writer's error (fusion/io/output_file.h)
    m = e.what();
  }
  EXPECT_TRUE(has(m, target + ": cannot write")) << m;
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 0u);
}

}  // namespace
