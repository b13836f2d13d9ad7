// The command line's contract: --version, --help on every command, one-line
// errors with non-zero exit codes.
#include <gtest/gtest.h>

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

}  // namespace
