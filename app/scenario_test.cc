#include "app/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "config/yaml_loader.h"

namespace omnimerge::app {
namespace {

Result<Scenario> Parse(const std::string& text) {
  return config::LoadYamlString<Scenario>(text, "test.yaml");
}

constexpr const char* kRun = "version: 1\nname: t\nrun:\n  name: a\n  start: {pose: [0, 0, 0]}\n  route: [[1, 0]]\n";

TEST(Scenario, ShippedScenariosLoad) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(OMNIMERGE_SOURCE_DIR "/scenarios")) {
    const auto s = LoadScenario(e.path().string());
    EXPECT_TRUE(s.ok()) << e.path() << ": " << s.status().message();
    ++n;
  }
  EXPECT_GE(n, 4);
}

TEST(Scenario, ValuesARunCannotDriveAreErrorsNamingTheLine) {
  ASSERT_TRUE(Parse(kRun).ok()) << Parse(kRun).status().message();
  // A run may ask for up to 1e6 s of simulated time, not more.
  EXPECT_TRUE(Parse(std::string(kRun) + "  duration: 1e6\n").ok());
  const auto too_long = Parse(std::string(kRun) + "  duration: 1e7\n");
  ASSERT_FALSE(too_long.ok());
  EXPECT_NE(too_long.status().message().find("test.yaml:4"), std::string::npos) << too_long.status().message();
  EXPECT_NE(too_long.status().message().find("duration must be in (0, 1e6] s"), std::string::npos);
  // Not-a-number and infinite values never reach the run.
  for (const char* bad : {"  duration: .inf\n", "  speed: .nan\n"}) {
    const auto s = Parse(std::string(kRun) + bad);
    ASSERT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.status().message().find("finite"), std::string::npos) << s.status().message();
  }
  const auto nan_pose = Parse("version: 1\nname: t\nrun:\n  name: a\n  start: {pose: [0, .nan, 0]}\n  route: [[1, 0]]\n");
  ASSERT_FALSE(nan_pose.ok());
  EXPECT_NE(nan_pose.status().message().find("test.yaml:5"), std::string::npos) << nan_pose.status().message();
  const auto nan_waypoint = Parse("version: 1\nname: t\nrun:\n  name: a\n  start: {pose: [0, 0, 0]}\n  route: [[1, .inf]]\n");
  ASSERT_FALSE(nan_waypoint.ok());
  // A file without the run under test, or a run without a start, is an
  // error saying so (before, it ran and failed looking for region '').
  for (const char* text : {"", "version: 1\nname: t\n"}) {
    const auto s = Parse(text);
    ASSERT_FALSE(s.ok()) << "'" << text << "'";
    EXPECT_NE(s.status().message().find("the run under test (key 'run'): run needs a name"), std::string::npos)
        << s.status().message();
  }
  const auto no_start = Parse("version: 1\nname: t\nrun:\n  name: a\n  route: [[1, 0]]\n");
  ASSERT_FALSE(no_start.ok());
  EXPECT_NE(no_start.status().message().find("start needs exactly one of pose, start or region (got 0)"),
            std::string::npos) << no_start.status().message();
  // A negative seed is not read as a huge unsigned one.
  const auto negative_seed = Parse(std::string(kRun) + "seed: -1\n");
  ASSERT_FALSE(negative_seed.ok());
  EXPECT_NE(negative_seed.status().message().find("seed"), std::string::npos) << negative_seed.status().message();
}

}  // namespace
}  // namespace omnimerge::app
