// The command line's contract: --version, --help on every command, one-line
// errors with non-zero exit codes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "app/exec_for_tests.h"
#include "robot/file_io.h"
#include "robot/log_format.h"

namespace {

using omnimerge::app::testing::Outcome;

Outcome Exec(const std::string& args) { return omnimerge::app::testing::Exec(std::string(OMNIMERGE_BIN) + " " + args); }

// The result.json a `slam` run wrote into `dir`.
nlohmann::json ReadResult(const std::string& dir) {
  std::ifstream in(dir + "/result.json");
  return nlohmann::json::parse(in);
}

// Writes `text` to TempDir()/name; the path.
std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  EXPECT_TRUE(omnimerge::WriteFileAtomically(path, text).ok()) << path;
  return path;
}

TEST(Cli, VersionAndHelp) {
  Outcome v = Exec("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("omnimerge ", 0), 0u) << v.out;
  Outcome h = Exec("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("demo"), std::string::npos);
  EXPECT_NE(h.out.find("log"), std::string::npos);
  for (const char* sub : {"demo", "log", "log info", "log import-carmen", "robot show"}) {
    Outcome r = Exec(std::string(sub) + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub << ": " << r.out;
  }
}

TEST(Cli, ErrorsAreOneLineAndNonZero) {
  for (const char* bad : {"", "no-such-command", "log info /nonexistent.omlog",
                          "demo --log /nonexistent.clf", "robot show --config /dev/null/x",
                          "slam --log /nonexistent.clf --out /tmp/x --max-range nan"}) {
    Outcome r = Exec(bad);
    EXPECT_NE(r.code, 0) << bad;
    EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "'" << bad << "' printed:\n" << r.out;
    EXPECT_NE(r.out.find("error"), std::string::npos) << r.out;
  }
  // A start pose the world does not have: the option, and the names it has.
  Outcome r = Exec("drive --world corridor --start nowhere --waypoints 5,1 --out " + testing::TempDir() + "/x.oml");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--start: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(west, centre, east)"), std::string::npos) << r.out;
  // The lasers to map with: one or two different sensor ids.
  for (const char* lasers : {"laser_front,laser_front", "laser_front,", "a,b,c"}) {
    Outcome l = Exec(std::string("slam --log /nonexistent.clf --out /tmp/x --lasers ") + lasers);
    EXPECT_NE(l.code, 0);
    EXPECT_NE(l.out.find("--lasers: expected one or two different sensor ids"), std::string::npos) << l.out;
  }
}

// --graph-options: a YAML file of PoseGraphOptions reaches the graph (one
// round: no loop search, where the defaults try 967 pairs on this log); a
// misspelt key, a value the options refuse and the ekf back end (no graph)
// are errors naming the file, line and key, before any scan is read.
TEST(Cli, SlamGraphOptionsFileReachesTheGraphAndBadOnesAreNamed) {
  const std::string log = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/urg04lx-demo.carmen.log";
  const std::string dir = testing::TempDir() + "/cli_graph_options";
  Outcome r = Exec("slam --log " + log + " --out " + dir + " --graph-options " +
                   WriteTemp("one_round.yaml", "rounds: 1\nsupernodal_cholesky: true\n"));
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json result = ReadResult(dir);
  EXPECT_NE(result.at("graph_options").get<std::string>().find("one_round.yaml"), std::string::npos);
  const nlohmann::json& g = result.at("graph");
  EXPECT_EQ(g.at("loop_candidates").get<int>(), 0);
  EXPECT_GT(g.at("step_edges").get<int>(), 200);
  const std::string typo = WriteTemp("typo.yaml", "rounds: 2\nsupernodal_cholesk: true\n");
  Outcome t = Exec("slam --log " + log + " --out " + dir + " --graph-options " + typo);
  EXPECT_NE(t.code, 0);
  EXPECT_NE(t.out.find(typo + ":2:1: unknown key 'supernodal_cholesk'"), std::string::npos) << t.out;
  const std::string zero = WriteTemp("zero.yaml", "rounds: 0\n");
  Outcome zs = Exec("slam --log " + log + " --out " + dir + " --graph-options " + zero);
  EXPECT_NE(zs.out.find(zero + ":1:1: pose graph: strides, gaps, rounds"), std::string::npos) << zs.out;
  Outcome e = Exec("slam --backend ekf --log " + log + " --out " + dir + " --graph-options " + zero);
  EXPECT_NE(e.out.find("--graph-options: the ekf back end runs no pose graph"), std::string::npos) << e.out;
}

// --laps drives the waypoints again: from the west end to x = 6 and back to
// x = 3 (5 + 3 m), then 3 -> 6 -> 3 once more (6 m); --loop alone returns
// to the first waypoint once. Waypoints count as reached 0.3 m short.
TEST(Cli, DriveLapsRepeatTheWaypoints) {
  const auto driven = [](const std::string& flags) {
    const std::string log = testing::TempDir() + "/laps.oml";
    Outcome d = Exec("drive --world corridor --start west --waypoints '6,1;3,1' --seconds 300 " + flags +
                     " --out " + log);
    EXPECT_EQ(d.code, 0) << d.out;
    Outcome i = Exec("log info " + log);
    const size_t at = i.out.find(" m driven");
    EXPECT_NE(at, std::string::npos) << i.out;
    return std::stod(i.out.substr(i.out.rfind(' ', at - 1) + 1));
  };
  const double one = driven(""), two = driven("--laps 2");
  EXPECT_NEAR(one, 8.0, 1.0);
  EXPECT_NEAR(two - one, 6.0, 1.0);
  const Outcome zero = Exec("drive --world corridor --start west --waypoints 6,1 --laps 0 --out " +
                            testing::TempDir() + "/x.oml");
  EXPECT_NE(zero.out.find("--laps"), std::string::npos);
}

// `--odometry-rate` sends the odometry at another rate (counted in
// SlamPutsEachBeamOfASweepingLaserWhereItWasTaken); one that does not divide
// the physics rate into whole steps is refused, and the message says so.
TEST(Cli, DriveRefusesAnOdometryRateOffThePhysicsSteps) {
  const Outcome d = Exec("drive --world corridor --start west --waypoints 6,1 --odometry-rate 33 --out " +
                         testing::TempDir() + "/x.oml");
  EXPECT_EQ(d.code, 1);
  EXPECT_NE(d.out.find("odometry rate 33 Hz is not a whole fraction of the 100 Hz physics rate"), std::string::npos)
      << d.out;
}

TEST(Cli, BadYamlNamesFileAndLine) {
  const std::string path = WriteTemp("bad_robot.yaml", "name: x\nbase:\n  wheels: 2\n");
  Outcome r = Exec("robot show --config " + path);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find(path + ":3:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("unknown key 'base.wheels'"), std::string::npos) << r.out;
}

TEST(Cli, LogInfoReadsRealCarmenLog) {
  Outcome r = Exec("log info --json " + std::string(OMNIMERGE_SHARED_DIR) +
               "/data/laser/urg04lx-demo.carmen.log");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"messages\": 278"), std::string::npos) << r.out;
}

// The benchmarks' JSON (docs/BENCHMARKS.md) on small inputs: the fields the
// figures are read from, and bad arguments refused in one line.
TEST(Cli, BenchEkfAndPsmPrintTheirJson) {
  Outcome e = Exec("bench ekf --landmarks 60 --updates 5 --active 10");
  ASSERT_EQ(e.code, 0) << e.out;
  const nlohmann::json j = nlohmann::json::parse(e.out);
  EXPECT_EQ(j.at("state_size"), 3 + 3 * 60);
  EXPECT_EQ(j.at("accepted"), 5);  // every update passes the benchmark's 1e9 gate
  for (const char* k : {"update_ms", "predict_ms", "local_update_ms", "compressed_local_update_ms"}) {
    EXPECT_GT(j.at(k).get<double>(), 0) << k;
  }
  Outcome p = Exec("bench psm --pairs 10");
  ASSERT_EQ(p.code, 0) << p.out;
  const nlohmann::json q = nlohmann::json::parse(p.out);
  for (const char* beams : {"682_beams", "1364_beams"}) {
    const double rate = q.at(beams).at("success_rate");
    EXPECT_GE(rate, 0.0) << beams;
    EXPECT_LE(rate, 1.0) << beams;
    EXPECT_GT(q.at(beams).at("ms_per_match").get<double>(), 0) << beams;
  }
  Outcome bad = Exec("bench ekf --landmarks 0");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("--landmarks"), std::string::npos) << bad.out;
}

// `slam` writes its three files (docs/slam.md, Formats) on the real URG-04LX
// log, for both back ends; `eval relations` on relations cut from the
// trajectory `slam` wrote gives zero error (the same run, the same bytes,
// up to the file's 6 decimals); bad arguments are one-line errors.
TEST(Cli, SlamWritesItsFilesAndEvalRelationsReadsThem) {
  const std::string log = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/urg04lx-demo.carmen.log";
  for (const std::string backend : {"graph", "ekf"}) {
    SCOPED_TRACE(backend);
    const std::string dir = testing::TempDir() + "/cli_slam_" + backend;
    Outcome r = Exec("slam --log " + log + " --out " + dir + " --backend " + backend);
    ASSERT_EQ(r.code, 0) << r.out;
    // This log has no odometry: the command says the scans carry the run.
    EXPECT_NE(r.out.find("the odometry never moves"), std::string::npos) << r.out;
    const nlohmann::json j = ReadResult(dir);
    EXPECT_EQ(j.at("version"), 1);
    EXPECT_EQ(j.at("backend"), backend);
    // The map's consistency: the real URG-04LX's scans (about 1 cm noise at
    // these ranges) agree to a centimetre or two where they overlap.
    const nlohmann::json& c = j.at("map_consistency");
    EXPECT_GT(c.at("pairs").get<int>(), 0);
    EXPECT_GT(c.at("mean_median_m").get<double>(), 0.002);
    EXPECT_LT(c.at("mean_median_m").get<double>(), 0.03);
    EXPECT_LE(c.at("worst").size(), 5u);
    EXPECT_LE(c.at("disagreeing_pairs").get<int>(), c.at("pairs").get<int>());
    // trajectory.txt: the header, then one pose per processed scan.
    std::ifstream tf(dir + "/trajectory.txt");
    std::string line;
    ASSERT_TRUE(std::getline(tf, line));
    EXPECT_EQ(line, "# omnimerge-trajectory 1");
    std::vector<std::vector<double>> poses;  // stamp_s x_m y_m theta_rad
    while (std::getline(tf, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      std::vector<double> v(4);
      ASSERT_TRUE(ls >> v[0] >> v[1] >> v[2] >> v[3]) << line;
      poses.push_back(v);
    }
    EXPECT_EQ(static_cast<int64_t>(poses.size()), j.at("scans").get<int64_t>() - j.at("scans_ignored").get<int64_t>());
    const cv::Mat map = cv::imread(dir + "/map.png");
    ASSERT_FALSE(map.empty());
    EXPECT_GT(map.cols, 100);
    EXPECT_GT(map.rows, 100);
    // Relations between scans 10 apart, from that trajectory (t1 t2 dx dy dz roll pitch yaw).
    ASSERT_GT(poses.size(), 200u);
    const std::string rel = dir + "/own.relations";
    int written = 0;
    {
      std::ofstream out(rel);
      for (size_t a = 0; a + 10 < poses.size(); a += 20) {
        const std::vector<double>&p = poses[a], &q = poses[a + 10];
        const double c = std::cos(p[3]), s = std::sin(p[3]), dx = q[1] - p[1], dy = q[2] - p[2];
        char buf[160];
        std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f %.6f 0 0 0 %.6f\n", p[0], q[0], c * dx + s * dy,
                      -s * dx + c * dy, std::remainder(q[3] - p[3], 2 * std::numbers::pi));
        out << buf;
        ++written;
      }
    }
    Outcome e = Exec("eval relations --log " + log + " --relations " + rel + " --backend " + backend);
    ASSERT_EQ(e.code, 0) << e.out;
    const nlohmann::json m = nlohmann::json::parse(e.out.substr(e.out.find('{')));
    EXPECT_EQ(m.at("relations"), written);
    EXPECT_EQ(m.at("skipped"), 0);
    EXPECT_LT(m.at("translational_error_mean").get<double>(), 1e-5);
    EXPECT_LT(m.at("rotational_error_mean_deg").get<double>(), 1e-3);
    for (const char* k : {"translational_error_std", "rotational_error_std_deg"}) EXPECT_TRUE(m.contains(k)) << k;
    // The same run against its own trajectory as the reference: no error.
    Outcome t = Exec("eval trajectory --log " + log + " --reference " + dir + "/trajectory.txt --backend " + backend +
                     " --picture " + dir + "/aligned.png");
    ASSERT_EQ(t.code, 0) << t.out;
    const cv::Mat aligned = cv::imread(dir + "/aligned.png");
    ASSERT_FALSE(aligned.empty());
    EXPECT_GT(aligned.cols, 100);
    EXPECT_GT(aligned.rows, 100);
    const nlohmann::json a = nlohmann::json::parse(t.out.substr(t.out.find('{')));
    EXPECT_EQ(a.at("version"), 1);
    EXPECT_EQ(a.at("poses").get<size_t>(), poses.size());
    EXPECT_EQ(a.at("skipped"), 0);
    EXPECT_LT(a.at("ate_rmse_m").get<double>(), 1e-5);
    // Scored on the same pairs at the same poses: the same figure.
    const nlohmann::json& both = a.at("map_consistency_on_reference_pairs");
    EXPECT_EQ(both.at("estimate").at("pairs"), both.at("reference").at("pairs"));
    EXPECT_NEAR(both.at("estimate").at("mean_median_m").get<double>(),
                both.at("reference").at("mean_median_m").get<double>(), 1e-5);
  }
  for (const std::string& bad : {"slam --log /nonexistent.clf --out " + testing::TempDir() + "/x",
                                "slam --log " + log + " --out " + testing::TempDir() + "/x --backend magic",
                                "eval relations --log " + log + " --relations /nonexistent.relations",
                                "eval trajectory --log " + log + " --reference /nonexistent.clf"}) {
    Outcome r = Exec(bad);
    EXPECT_NE(r.code, 0) << bad;
    EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << bad << " printed:\n" << r.out;
  }
}

// A long corridor with doors, driven at 3.7 cm a scan: most steps are
// corridor steps (PSM cannot measure the motion along the corridor, psm.h),
// fused with a prior. The previous step as that prior let the speed wander:
// the 78 m came out 1.4 m short (the odometry's own scale is 1.2 % short and
// its heading drifts 14 m to the side). With the trusted odometry as the
// prior of short steps (scan_odometry.h) the end lies within 0.11 m on
// seeds 1-3 (docs/slam.md, "Down a long corridor"); 0.3 m is about a fifth
// of this seed's error before (1.40 m).
// The built-in featureless corridor (40 x 2 m, no doors) the same way: only
// the odometry sees the motion along it; 5.65 m short before, 0.09 m now.
TEST(Cli, SlamMapsALongCorridorWithDoorsAtItsLength) {
  const std::string dir = testing::TempDir(), floor = dir + "/corridor_floor.yaml";
  Outcome w = Exec("world generate --seed 3 --rooms 30 --out " + floor);
  ASSERT_EQ(w.code, 0) << w.out;
  const auto xy = [](const nlohmann::json& v) {
    return std::vector<double>{v.at(0).get<double>(), v.at(1).get<double>()};
  };
  // Drives `world` from `start` to `goal` and maps the run: the map's end
  // against the drive's ground truth, m.
  const auto end_error = [&](const std::string& world, const std::string& start, const std::string& goal,
                             double length_m) {
    const std::string log = dir + "/corridor.oml", out = dir + "/corridor_slam";
    Outcome d = Exec("drive --world " + world + " --start " + start + " --waypoints " + goal +
                     " --seconds 400 --seed 2 --out " + log);
    EXPECT_EQ(d.code, 0) << d.out;
    const nlohmann::json drive = nlohmann::json::parse(d.out.substr(d.out.find('{')));
    EXPECT_TRUE(drive.at("route_done").get<bool>());
    const std::vector<double> from = xy(drive.at("start")), truth = xy(drive.at("ground_truth_end")),
                              odometry = xy(drive.at("odometry_end"));
    EXPECT_GT(truth[0] - from[0], length_m) << "the drive must cover the corridor";
    EXPECT_GT(std::hypot(odometry[0] - truth[0], odometry[1] - truth[1]), 1.0) << "the odometry alone must not do";
    Outcome s = Exec("slam --log " + log + " --out " + out);
    EXPECT_EQ(s.code, 0) << s.out;
    const nlohmann::json j = ReadResult(out);
    const std::vector<double> end = xy(j.at("final_pose"));  // in the map frame: the start pose, heading 0
    EXPECT_EQ(drive.at("start").at(2).get<double>(), 0.0);
    return std::hypot(from[0] + end[0] - truth[0], from[1] + end[1] - truth[1]);
  };
  EXPECT_LT(end_error(floor, "corridor", "79,0.9", 75), 0.3);
  EXPECT_LT(end_error("corridor", "west", "38,1", 35), 0.3);
}

// The EKF alone (the seed's system) down the generated floor's 78 m corridor,
// there, back and there again (seed 1): right after true place closures its
// place search accepted aliases 1-17 m down the corridor, and the map ended
// 16.4 m short. A closure that soon after another must pass a chi-square gate
// (ekf_slam.h, place search): 0.37 m.
TEST(Cli, SlamEkfAloneKeepsTheLengthOfACorridorDrivenThereAndBack) {
  const std::string dir = testing::TempDir(), floor = dir + "/there_back_floor.yaml";
  const std::string log = dir + "/there_back.oml", out = dir + "/there_back_slam";
  ASSERT_EQ(Exec("world generate --seed 3 --rooms 30 --out " + floor).code, 0);
  Outcome d = Exec("drive --world " + floor + " --start corridor --waypoints \"79,0.9;1.5,0.9;79,0.9\" "
                   "--seconds 1000 --seed 1 --out " + log);
  ASSERT_EQ(d.code, 0) << d.out;
  const nlohmann::json drive = nlohmann::json::parse(d.out.substr(d.out.find('{')));
  ASSERT_TRUE(drive.at("route_done").get<bool>());
  Outcome s = Exec("slam --backend ekf --log " + log + " --out " + out);
  ASSERT_EQ(s.code, 0) << s.out;
  const nlohmann::json j = ReadResult(out);
  const auto& from = drive.at("start");
  const auto& truth = drive.at("ground_truth_end");
  const auto& end = j.at("final_pose");  // in the map frame: the start pose, heading 0
  ASSERT_EQ(from.at(2).get<double>(), 0.0);
  EXPECT_LT(std::hypot(from.at(0).get<double>() + end.at(0).get<double>() - truth.at(0).get<double>(),
                       from.at(1).get<double>() + end.at(1).get<double>() - truth.at(1).get<double>()),
            1.0);
}

// One lap of the G15 loop of scenarios/seed000-exp1.yaml (61 s of driving).
const std::string kG15Loop =
    "drive --start g15 --waypoints \"3.0,3.2;2.0,3.5;2.0,6.25;2.4,8.6;8.8,8.6;10.6,8.3;10.6,5.5;9.0,3.3\" "
    "--seconds 100";

// Two lasers on their own clocks (`drive --laser-phase`: the rear scans 50 ms
// after the front) map as well as two triggered together: the rear scan is
// moved by the odometry to where the front scanned. Measured on this loop
// (seeds 3-5, map consistency): together 0.0079-0.0084 m; apart 0.0084 m,
// and 0.0119-0.0122 m before the rear scans were moved. Two 5 Hz lasers, the
// rear scanning half-way between the front's scans (100 ms from both), pair
// too (the window is half the front's period): seeds 3 and 4, together
// 0.0081 / 0.0079 m, apart 0.0086 / 0.0082 m; with a fixed 60 ms window every
// front scan was alone (0.0098 / 0.0106 m), and before that no scan was
// processed at all ("no usable laser scans").
TEST(Cli, SlamCombinesTwoLasersScanningApartWhereEachScanned) {
  const std::string dir = testing::TempDir();
  const auto consistency = [&](const std::string& lasers) {
    const std::string log = dir + "/phase.oml", out = dir + "/phase_slam";
    Outcome d = Exec(kG15Loop + " --seed 3 --out " + log + lasers);
    EXPECT_EQ(d.code, 0) << d.out;
    Outcome s = Exec("slam --log " + log + " --out " + out);
    EXPECT_EQ(s.code, 0) << s.out;
    const nlohmann::json j = ReadResult(out);
    EXPECT_LE(j.at("scans_alone").get<int64_t>(), 1);  // the last front scan: its partner came after the end
    return j.at("map_consistency").at("mean_median_m").get<double>();
  };
  const double together = consistency(""), apart = consistency(" --laser-phase 0,0.05");
  EXPECT_LT(apart, 1.2 * together) << "together " << together;
  const double slow_together = consistency(" --laser-rate 5"),
               slow_apart = consistency(" --laser-rate 5 --laser-phase 0,0.1");
  EXPECT_LT(slow_apart, 1.2 * slow_together) << "together " << slow_together;
  // A phase the 100 Hz physics cannot step on is an error naming the option.
  Outcome bad = Exec("drive --start g15 --waypoints 3,3 --laser-phase 0,0.055 --out " + dir + "/bad.oml");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("laser_phase"), std::string::npos) << bad.out;
}

// A CARMEN log of a robot with a front and a rear laser as CARMEN's logger
// writes one: ROBOTLASER1 and ROBOTLASER2 lines, each with the laser's pose and
// the robot's odometry pose at the scan (interpolated between odometry
// messages, as CARMEN's robot module does), the rear scanning 50 ms after the
// front. Written from the simulator's drive, it maps as the drive's own log
// does: the rear laser read, mounted from its lines' two poses, and combined.
TEST(Cli, SlamReadsTheRearLaserOfACarmenLogAndCombinesIt) {
  using namespace omnimerge;
  const std::string dir = testing::TempDir(), log = dir + "/rear.oml";
  Outcome d = Exec(kG15Loop + " --seed 4 --laser-phase 0,0.05 --out " + log);
  ASSERT_EQ(d.code, 0) << d.out;
  auto reader = LogReader::Open(log);
  ASSERT_TRUE(reader.ok());
  std::vector<Odometry> odometry;
  std::vector<LogRecord> scans;
  while (true) {
    auto r = reader->Next();
    ASSERT_TRUE(r.ok()) << r.status().message();
    if (!r->has_value()) break;
    if (const auto* o = std::get_if<Odometry>(&(*r)->data)) odometry.push_back(*o);
    if (std::holds_alternative<LaserScan>((*r)->data)) scans.push_back(std::move(**r));
  }
  ASSERT_GT(odometry.size(), 100u);
  // X_OB at t: linear between the odometry messages around it.
  const auto odometry_at = [&](Time t) {
    size_t k = 1;
    while (k + 1 < odometry.size() && odometry[k].stamp < t) ++k;
    const Odometry &a = odometry[k - 1], &b = odometry[k];
    const double f = std::clamp((t - a.stamp).seconds() / (b.stamp - a.stamp).seconds(), 0.0, 1.0);
    return Pose2{a.X_OB.x + f * (b.X_OB.x - a.X_OB.x), a.X_OB.y + f * (b.X_OB.y - a.X_OB.y),
                 NormalizeAngle(a.X_OB.theta + f * NormalizeAngle(b.X_OB.theta - a.X_OB.theta))};
  };
  std::string both, front;
  for (const LogRecord& r : scans) {
    const auto& s = std::get<LaserScan>(r.data);
    const bool rear = r.sensor_id == "laser_rear";
    const Pose2 X_OB = odometry_at(s.stamp), X_OL = X_OB * s.X_BL;
    char head[128];
    std::snprintf(head, sizeof(head), "ROBOTLASER%d 0 %.6f %.6f %.8f %.3f 0.01 0 %zu", rear ? 2 : 1, s.angle_min,
                  s.angle_increment * (s.ranges.size() - 1), s.angle_increment, s.range_max, s.ranges.size());
    std::string line = head;
    for (float v : s.ranges) line += " " + std::to_string(std::isfinite(v) ? v : s.range_max);
    char tail[256];
    std::snprintf(tail, sizeof(tail), " 0 %.6f %.6f %.6f %.6f %.6f %.6f 0 0 0 0 0 %.6f h %.6f\n", X_OL.x, X_OL.y,
                  X_OL.theta, X_OB.x, X_OB.y, X_OB.theta, s.stamp.seconds(), s.stamp.seconds());
    line += tail;
    both += line;
    if (!rear) front += line;
  }
  const auto slam = [&](const std::string& path, const std::string& text) {
    if (!text.empty()) std::ofstream(path) << text;
    const std::string out = path + "_slam";
    Outcome s = Exec("slam --log " + path + " --out " + out);
    EXPECT_EQ(s.code, 0) << s.out;
    return std::pair{ReadResult(out), s.out};
  };
  const auto [own, own_out] = slam(log, "");
  const auto [carmen, carmen_out] = slam(dir + "/rear.clf", both);
  const auto front_only = slam(dir + "/front.clf", front).first;
  // --lasers laser_front: the rear scans left out, the map of the front lines alone. The rear lines'
  // odometry poses are still read, micrometres off the front's a step, and the graph's odometry edges,
  // at 0.05 of their nominal sigma on this simulated odometry (pose_graph.h), carry that into the map:
  // measured 0.2 mm at the end (under 0.1 mm at the nominal sigma).
  Outcome f = Exec("slam --log " + dir + "/rear.clf --out " + dir + "/rear_front_only --lasers laser_front");
  EXPECT_EQ(f.code, 0) << f.out;
  const nlohmann::json front_by_option = ReadResult(dir + "/rear_front_only");
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(front_by_option.at("final_pose").at(k).get<double>(), front_only.at("final_pose").at(k).get<double>(),
                1e-3);
  }
  EXPECT_NE(carmen_out.find("rear laser's (ROBOTLASER2 lines)"), std::string::npos) << carmen_out;
  EXPECT_EQ(carmen.at("scans").get<int64_t>(), own.at("scans").get<int64_t>());
  EXPECT_LE(carmen.at("scans_alone").get<int64_t>(), 1);
  const auto consistency = [](const nlohmann::json& j) {
    return j.at("map_consistency").at("mean_median_m").get<double>();
  };
  // Measured: the drive's own log 0.0084 m, the CARMEN log 0.0081 m, its front laser alone 0.0098 m.
  EXPECT_LT(consistency(carmen), 1.2 * consistency(own));
  EXPECT_LT(consistency(carmen), consistency(front_only));
}

// A URG-04LX sweeps its 682 beams in 67 ms, 2 cm and 1.3 degrees of a turn
// at 0.37 m/s and 0.33 rad/s. Driven with the sweep simulated (`drive
// --laser-sweep`), the SLAM puts each beam where the laser was at the stamp
// (the scans' time_increment, the odometry's rates). The control is the same
// log with time_increment 0 (the sweep unknown): each scan looks taken half a
// sweep later, its heading off by the turn over 33 ms (0.6 degrees rms on this
// loop). The same drives with odometry at 100 Hz (`--odometry-rate`), whose
// 10 ms steps each have the wheels' noise over 4 mm, have their sweeps' rates
// fitted to the odometry's poses (ekf_slam.h, "Two lasers"). Measured against
// the drive's ground truth (`drive --truth`), one lap each of seeds 3, 4 and 5.
TEST(Cli, SlamPutsEachBeamOfASweepingLaserWhereItWasTaken) {
  using namespace omnimerge;
  // Summed over the three drives: on one lap the position error is mostly how
  // far the lap's heading drifts before its loop closes, which varies with the
  // draw (seed 3 alone once measured 0.026 m put, 0.023 m as it came;
  // docs/slam.md, "A base that ramps its speeds during the sweep").
  double rotation[3] = {}, position[3] = {}, consistent[3] = {};  // [put, as it came, put at 100 Hz]
  for (const int seed : {3, 4, 5}) {
    const std::string dir = testing::TempDir(), log = dir + "/sweep.oml", truth = dir + "/sweep.truth";
    const std::string fast = dir + "/sweep_fast.oml", fast_truth = dir + "/sweep_fast.truth";
    const std::string drive = kG15Loop + " --seed " + std::to_string(seed) + " --laser-sweep";
    Outcome d = Exec(drive + " --out " + log + " --truth " + truth);
    ASSERT_EQ(d.code, 0) << d.out;
    d = Exec(drive + " --odometry-rate 100 --out " + fast + " --truth " + fast_truth);
    ASSERT_EQ(d.code, 0) << d.out;
    const std::string unknown = dir + "/sweep_unknown.oml";
    int odometry[2] = {};  // messages [10 Hz, 100 Hz]
    {
      auto reader = LogReader::Open(log);
      auto writer = LogWriter::Create(unknown);
      ASSERT_TRUE(reader.ok() && writer.ok());
      while (true) {
        auto r = reader->Next();
        ASSERT_TRUE(r.ok()) << r.status().message();
        if (!r->has_value()) break;
        odometry[0] += std::holds_alternative<Odometry>((*r)->data);
        if (auto* s = std::get_if<LaserScan>(&(*r)->data)) {
          EXPECT_GT(s->time_increment, 0.0f);
          s->time_increment = 0;
        }
        ASSERT_TRUE(writer->Write(**r).ok());
      }
      ASSERT_TRUE(writer->Close().ok());
    }
    auto reader = LogReader::Open(fast);
    ASSERT_TRUE(reader.ok());
    for (auto r = reader->Next(); r.ok() && r->has_value(); r = reader->Next()) {
      odometry[1] += std::holds_alternative<Odometry>((*r)->data);
    }
    EXPECT_NEAR(odometry[1], 10 * odometry[0], 10) << "--odometry-rate 100";
    for (int k = 0; k < 3; ++k) {
      const std::string& in = k == 0 ? log : k == 1 ? unknown : fast;
      Outcome e = Exec("eval trajectory --log " + in + " --reference " + (k == 2 ? fast_truth : truth) + " --json");
      ASSERT_EQ(e.code, 0) << e.out;
      const nlohmann::json j = nlohmann::json::parse(e.out.substr(e.out.find('{')));
      rotation[k] += j.at("rotation_rmse_deg").get<double>();
      position[k] += j.at("ate_rmse_m").get<double>();
      consistent[k] += j.at("run").at("map_consistency").at("mean_median_m").get<double>();
    }
  }
  // Measured (summed): heading 0.48 against 2.05 degrees, position 0.039
  // against 0.081 m, consistency 0.0236 against 0.0277 m. At 100 Hz: heading
  // 0.48 degrees (1.35 with the rates' line through two 10 ms steps),
  // consistency 0.0236 m (0.0248).
  EXPECT_LT(rotation[0], 0.5 * rotation[1]);
  EXPECT_LT(position[0], position[1]);
  EXPECT_LT(consistent[0], consistent[1]);
  EXPECT_LT(rotation[2], 1.5 * rotation[0]);
  EXPECT_LT(consistent[2], 1.03 * consistent[0]);
}

// `--odometry-bias 0,0,-0.2`: the wheel distances say every turn is 25 %
// larger than it was (a nominal wheel separation 20 % over the effective
// one). The SLAM's estimate of the odometry's turn scale (nav/slam/
// turn_scale.h), in the run's result, finds 0.8 from the scan-matched
// steps of one lap (12-13 chunks of 0.5 rad, each off by the wheels' noise
// over it, 1-3 %; measured 0.802, seeds 4 and 5 0.799 and 0.806). A bias
// with a value missing or out of range is refused, named.
TEST(Cli, SlamEstimatesTheTurnScaleOfOdometryThatOverReadsTurns) {
  const std::string dir = testing::TempDir(), log = dir + "/biased.oml", truth = dir + "/biased.truth";
  Outcome d = Exec(kG15Loop + " --seed 3 --laser-sweep --odometry-bias 0,0,-0.2 --out " + log + " --truth " + truth);
  ASSERT_EQ(d.code, 0) << d.out;
  const Outcome e = Exec("eval trajectory --log " + log + " --reference " + truth + " --json");
  ASSERT_EQ(e.code, 0) << e.out;
  const nlohmann::json j = nlohmann::json::parse(e.out.substr(e.out.find('{')));
  EXPECT_NEAR(j.at("run").at("odometry_turn_scale").get<double>(), 0.8, 0.02) << j.at("run").dump();
  EXPECT_GE(j.at("run").at("odometry_turn_scale_chunks").get<int>(), 4);
  d = Exec("drive --world corridor --start west --waypoints 6,1 --odometry-bias 0,0 --out " + dir + "/x.oml");
  EXPECT_EQ(d.code, 1);
  EXPECT_NE(d.out.find("--odometry-bias: expected LEFT,RIGHT,SEPARATION"), std::string::npos) << d.out;
  d = Exec("drive --world corridor --start west --waypoints 6,1 --odometry-bias 0,0.6,0 --out " + dir + "/x.oml");
  EXPECT_EQ(d.code, 1);
  EXPECT_NE(d.out.find("odometry biases must be in (-0.5, 0.5)"), std::string::npos) << d.out;
}

// The simulator's odometry (0.005 m/sqrt(m) per wheel: under a millimetre
// over a 3.7 cm step) is far better than the odometry-translation edges'
// nominal sigma (0.05 m + 5 % of the step); the graph scales that sigma by
// the odometry's spread about its well-measured steps (pose_graph.h). The
// spread is the odometry's and PSM's together, about 1.6 mm a step: a factor
// near 0.03. With it, one lap each of seeds 3, 4 and 5 lands nearer the
// drive's truth than with the nominal sigma (measured summed: 0.0337
// against 0.0404 m; six seeds, each one better).
TEST(Cli, TheGraphWeighsTheOdometryByItsMeasuredSpread) {
  const std::string dir = testing::TempDir(), nominal = dir + "/nominal_odometry.yaml";
  {
    std::ofstream f(nominal);
    f << "estimate_odometry_edge_sigma: false\nodometry_edge_huber_sigma: 0\n";
  }
  double position[2] = {};  // m, summed: [nominal, estimated]
  for (const int seed : {3, 4, 5}) {
    const std::string log = dir + "/spread.oml", truth = dir + "/spread.truth";
    const Outcome d = Exec(kG15Loop + " --seed " + std::to_string(seed) + " --out " + log + " --truth " + truth);
    ASSERT_EQ(d.code, 0) << d.out;
    for (int k = 0; k < 2; ++k) {
      const Outcome e = Exec("eval trajectory --log " + log + " --reference " + truth + " --json" +
                             (k == 0 ? " --graph-options " + nominal : std::string()));
      ASSERT_EQ(e.code, 0) << e.out;
      const nlohmann::json j = nlohmann::json::parse(e.out.substr(e.out.find('{')));
      position[k] += j.at("ate_rmse_m").get<double>();
      const double factor = j.at("run").at("graph").at("odometry_edge_factor").get<double>();
      if (k == 0) {
        EXPECT_EQ(factor, 1.0);
      } else {
        EXPECT_GT(factor, 0.02) << "seed " << seed;
        EXPECT_LT(factor, 0.06) << "seed " << seed;
      }
    }
  }
  EXPECT_LT(position[1], 0.95 * position[0]);
}

}  // namespace
