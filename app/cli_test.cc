// The command line's contract: --version, --help on every command, one-line
// errors with non-zero exit codes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "app/exec_for_tests.h"

namespace {

using omnimerge::app::testing::Outcome;

Outcome Exec(const std::string& args) { return omnimerge::app::testing::Exec(std::string(OMNIMERGE_BIN) + " " + args); }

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
                          "demo --log /nonexistent.clf", "robot show --config /dev/null/x"}) {
    Outcome r = Exec(bad);
    EXPECT_NE(r.code, 0) << bad;
    EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "'" << bad << "' printed:\n" << r.out;
    EXPECT_NE(r.out.find("error"), std::string::npos) << r.out;
  }
}

TEST(Cli, BadYamlNamesFileAndLine) {
  const std::string path = testing::TempDir() + "/bad_robot.yaml";
  FILE* f = fopen(path.c_str(), "w");
  fputs("name: x\nbase:\n  wheels: 2\n", f);
  fclose(f);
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

}  // namespace
