// `dqpose eval` end to end on the real MoCap2GT recording: against itself, against copies
// moved by a known SE3 / Sim3, shifted in time, in another format; usage and input errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dq/exp_log.h"
#include "fusion/io/pose_log.h"
#include "fusion/io/text_scan.h"
#include "support/quat_testing.h"
#include "support/run_binary.h"
#include "support/test_paths.h"

using namespace dqpose;

namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kData = test::testDataDir();
const std::string kMocap = kData + "/mocap2gt/real/mocap_data.txt";
constexpr std::size_t kMocapRows = 22562;  // 300 Hz, 75.2 s

nlohmann::json runJson(const std::vector<std::string>& args) {
  std::vector<std::string> all = {"eval"};
  all.insert(all.end(), args.begin(), args.end());
  all.push_back("--json");
  const test::RunResult r = test::runDqpose(all);
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.err, "") << r;
  return nlohmann::json::parse(r.out);
}

/// The mocap log moved by p -> s R p + t, q -> R q, written as TUM into dir.
std::string movedCopy(const test::ScratchDir& dir, const Eigen::Quaterniond& r,
                      const Eigen::Vector3d& t, double s) {
  fusion::PoseLog log = fusion::readPoseLog(kMocap);
  for (std::size_t i = 0; i < log.size(); ++i) {
    log.rotation[i] = r * log.rotation[i];
    log.position[i] = s * (r * log.position[i]) + t;
  }
  const std::string path = dir.file("moved.tum");
  fusion::writeTum(path, log);
  return path;
}

Eigen::Quaterniond jsonQuat(const nlohmann::json& xyzw) {
  return dq::quatFromXyzw(xyzw[0].get<double>(), xyzw[1].get<double>(), xyzw[2].get<double>(),
                          xyzw[3].get<double>());
}

TEST(CliEval, RealMocapAgainstItself) {
  const nlohmann::json j = runJson({"--ref", kMocap, "--est", kMocap});
  EXPECT_EQ(j["matched"], kMocapRows);
  EXPECT_EQ(j["ref"]["poses"], kMocapRows);
  EXPECT_EQ(j["max_abs_dt_s"], 0.0);
  for (const char* part : {"ape", "rpe"}) {
    for (const char* kind : {"translation_m", "rotation_deg"}) {
      EXPECT_EQ(j[part][kind]["rmse"], 0.0) << part << " " << kind;
      EXPECT_EQ(j[part][kind]["max"], 0.0) << part << " " << kind;
    }
  }
  EXPECT_EQ(j["rpe"]["pairs"], kMocapRows - 300);  // delta 1 s at 300 Hz
  EXPECT_EQ(runJson({"--ref", kMocap, "--est", kMocap, "--delta", "0.5"})["rpe"]["pairs"],
            kMocapRows - 150);
}

TEST(CliEval, HumanTableByDefault) {
  const test::RunResult r =
      test::runDqpose({"eval", "--ref", kMocap, "--est", kMocap, "--align", "se3"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.out, HasSubstr("matched    22562 pairs within max-dt 0.001 s"));
  EXPECT_THAT(r.out, HasSubstr("alignment  se3: est -> ref  scale 1,"));
  for (const char* row : {"APE trans [m]", "APE rot [deg]", "RPE trans [m]", "RPE rot [deg]"}) {
    EXPECT_THAT(r.out, HasSubstr(row));
  }
  EXPECT_THAT(r.out, HasSubstr("rmse        mean      median         std         min         max"));
}

TEST(CliEval, KnownSe3PerturbationRecovered) {
  const test::ScratchDir dir;
  const Eigen::Quaterniond r = dq::quatExp(Eigen::Vector3d(0.2, -0.4, 1.1));
  const Eigen::Vector3d t(0.5, -2.0, 0.75);
  const std::string moved = movedCopy(dir, r, t, 1.0);

  // Unaligned: every rotation error is the angle of R; positions are off by metres.
  const nlohmann::json raw = runJson({"--ref", kMocap, "--est", moved});
  const double angle_deg = dq::rotationAngle(r) * 180.0 / M_PI;
  EXPECT_NEAR(raw["ape"]["rotation_deg"]["min"].get<double>(), angle_deg, 1e-9);
  EXPECT_NEAR(raw["ape"]["rotation_deg"]["max"].get<double>(), angle_deg, 1e-9);
  EXPECT_GT(raw["ape"]["translation_m"]["min"].get<double>(), 0.5);

  const nlohmann::json j = runJson({"--ref", kMocap, "--est", moved, "--align", "se3"});
  EXPECT_EQ(j["alignment"]["method"], "se3");
  EXPECT_TRUE(test::sameRotation(jsonQuat(j["alignment"]["rotation_xyzw"]), r.conjugate(), 1e-12));
  const Eigen::Vector3d t_back(j["alignment"]["translation_m"][0].get<double>(),
                               j["alignment"]["translation_m"][1].get<double>(),
                               j["alignment"]["translation_m"][2].get<double>());
  EXPECT_LT((t_back + r.conjugate() * t).norm(), 1e-12);
  EXPECT_EQ(j["alignment"]["scale"], 1.0);
  EXPECT_LT(j["ape"]["translation_m"]["max"].get<double>(), 1e-12);
  EXPECT_LT(j["ape"]["rotation_deg"]["max"].get<double>(), 1e-9);
  EXPECT_LT(j["rpe"]["translation_m"]["max"].get<double>(), 1e-12);
}

TEST(CliEval, KnownSim3PerturbationRecovered) {
  const test::ScratchDir dir;
  const Eigen::Quaterniond r = dq::quatExp(Eigen::Vector3d(-1.0, 0.5, 0.25));
  const std::string moved = movedCopy(dir, r, Eigen::Vector3d(3, 1, -1), 0.5);
  const nlohmann::json j = runJson({"--ref", kMocap, "--est", moved, "--align", "sim3"});
  EXPECT_NEAR(j["alignment"]["scale"].get<double>(), 2.0, 1e-12);
  EXPECT_TRUE(test::sameRotation(jsonQuat(j["alignment"]["rotation_xyzw"]), r.conjugate(), 1e-12));
  EXPECT_LT(j["ape"]["translation_m"]["max"].get<double>(), 1e-12);
  const nlohmann::json se3 = runJson({"--ref", kMocap, "--est", moved, "--align", "se3"});
  EXPECT_GT(se3["ape"]["translation_m"]["rmse"].get<double>(), 0.05);  // scale left uncorrected
}

TEST(CliEval, TimeShiftAndMaxDt) {
  // 1.5 ms later: the nearest ref time of every est time is 1.5 ms away (the next is 1.83 ms).
  const test::ScratchDir dir;
  fusion::PoseLog log = fusion::readPoseLog(kMocap);
  for (std::int64_t& t : log.t_ns) t += 1500000;
  const std::string late = dir.file("late.tum");
  fusion::writeTum(late, log);
  const test::RunResult r = test::runDqpose({"eval", "--ref", kMocap, "--est", late});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_EQ(r.err, "dqpose: error: no timestamps of " + late + " match " + kMocap +
                       " within max-dt 0.001 s (ref spans [0.003333333, 75.206666667] s, est spans "
                       "[0.004833333, "
                       "75.208166667] s)\n");
  EXPECT_EQ(r.out, "");
  const nlohmann::json j = runJson({"--ref", kMocap, "--est", late, "--max-dt", "0.0016"});
  EXPECT_EQ(j["matched"], kMocapRows);
  EXPECT_EQ(j["max_abs_dt_s"], 0.0015);
  EXPECT_EQ(j["max_dt_s"], 0.0016);
}

TEST(CliEval, EurocAndKittiInputs) {
  const test::ScratchDir dir;
  // The mocap log as EuRoC CSV (integer ns, w first): the same poses bit for bit.
  const fusion::PoseLog log = fusion::readPoseLog(kMocap);
  std::string csv = "#timestamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, q_z\n";
  for (std::size_t i = 0; i < log.size(); ++i) {
    csv += std::to_string(log.t_ns[i]);
    const Eigen::Quaterniond& q = log.rotation[i];
    for (double v : {log.position[i].x(), log.position[i].y(), log.position[i].z(), q.w(), q.x(),
                     q.y(), q.z()}) {
      csv += ",";
      fusion::text::appendShortest(csv, v);
    }
    csv += "\n";
  }
  const std::string euroc = dir.write("gt.csv", csv);
  const nlohmann::json j = runJson({"--ref", kMocap, "--est", euroc});
  EXPECT_EQ(j["matched"], kMocapRows);
  EXPECT_EQ(j["ape"]["translation_m"]["max"], 0.0);
  EXPECT_EQ(j["ape"]["rotation_deg"]["max"], 0.0);

  const test::RunResult forced =
      test::runDqpose({"eval", "--ref", kMocap, "--est", euroc, "--est-format", "tum"});
  EXPECT_EQ(forced.exit_code, 1) << forced;
  EXPECT_THAT(forced.err, StartsWith("dqpose: error: " + euroc + ":2: expected 8 columns"));

  const std::string kitti = kData + "/io/kitti_poses.txt";
  const std::string times = kData + "/io/kitti_times.txt";
  const nlohmann::json k = runJson({"--ref", kitti, "--ref-times", times, "--est", kitti,
                                    "--est-rate", "9.646"});  // ~ the same times
  EXPECT_EQ(k["matched"], 4);
  EXPECT_EQ(k["ape"]["translation_m"]["max"], 0.0);
  const test::RunResult untimed = test::runDqpose({"eval", "--ref", kitti, "--est", kitti});
  EXPECT_EQ(untimed.exit_code, 1) << untimed;
  EXPECT_EQ(untimed.err, "dqpose: error: " + kitti +
                             ": a KITTI pose log has no timestamps: give a times file or a rate\n");
}

TEST(CliEval, InputErrorsExit1WithFileAndLine) {
  const test::ScratchDir dir;
  const std::string missing = dir.file("missing.tum");
  const test::RunResult r = test::runDqpose({"eval", "--ref", kMocap, "--est", missing});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_EQ(r.err, "dqpose: error: " + missing + ": cannot open: No such file or directory\n");
  EXPECT_EQ(r.out, "");
  const std::string bad = dir.write("bad.tum", "0 0 0 0 0 0 0 1\n1.0 2.0 nan 0 0 0 0 1\n");
  const test::RunResult b = test::runDqpose({"eval", "--ref", bad, "--est", kMocap, "--json"});
  EXPECT_EQ(b.exit_code, 1) << b;
  EXPECT_EQ(b.err, "dqpose: error: " + bad + ":2: column 3 (ty): not finite: 'nan'\n");
  EXPECT_EQ(b.out, "");
  const std::string line =
      dir.write("line.tum", "0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n");
  const test::RunResult d =
      test::runDqpose({"eval", "--ref", line, "--est", line, "--align", "sim3"});
  EXPECT_EQ(d.exit_code, 1) << d;
  EXPECT_THAT(d.err,
              StartsWith("dqpose: error: cannot align " + line + " to " + line + " (sim3): "));
}

TEST(CliEval, UsageErrorsExit2) {
  const std::vector<std::vector<std::string>> cases = {
      {"eval", "--ref", kMocap},
      {"eval", "--est", kMocap},
      {"eval", "--ref", kMocap, "--est", kMocap, "--align", "umeyama"},
      {"eval", "--ref", kMocap, "--est", kMocap, "--max-dt", "-1"},
      {"eval", "--ref", kMocap, "--est", kMocap, "--max-dt", "abc"},
      {"eval", "--ref", kMocap, "--est", kMocap, "--delta", "0"},
      {"eval", "--ref", kMocap, "--est", kMocap, "--ref-format", "xml"},
      {"eval", "--ref", kMocap, "--est", kMocap, "--est-rate", "-3"},
      {"eval", "--ref", kMocap, "--est", kMocap, "stray"},
  };
  for (const auto& args : cases) {
    const test::RunResult r = test::runDqpose(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(r.err, StartsWith("dqpose: error: ")) << r;
    EXPECT_EQ(r.out, "") << r;
  }
}

}  // namespace
