// Online map merging end to end: seed 000's first experiment (a partial map
// of lab G15 is built by an earlier run, the robot restarts at a random place
// in G15 and must merge with it once, correctly, with an accurate transform),
// and planned tours in a generated world.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <fstream>

#include "app/scenario_runner.h"
#include "nav/map/saved_map.h"

namespace omnimerge::app {
namespace {

// Runs scenarios/<file> into a temporary folder, `world` replacing its world
// when not empty.
Result<RunReport> RunBuiltIn(const std::string& file, const std::string& out, const std::string& world = "") {
  const std::string root = OMNIMERGE_SOURCE_DIR;
  OM_ASSIGN_OR_RETURN(Scenario scenario, LoadScenario(root + "/scenarios/" + file));
  if (!world.empty()) scenario.world = world;
  RunScenarioOptions o;
  o.out_dir = out;
  o.scenario_dir = root + "/scenarios";
  return RunScenario(scenario, o);
}

#define SKIP_WITHOUT_EGL(report)                                                      \
  if (!(report).ok() && (report).status().code() == StatusCode::kUnavailable) {      \
    GTEST_SKIP() << "no EGL here: " << (report).status().message();                  \
  }

TEST(MergeScenario, PartialMapOfG15MergesOnceAndAccurately) {
  const std::string out = testing::TempDir() + "/merge_scenario";
  auto report = RunBuiltIn("seed000-exp1.yaml", out);
  SKIP_WITHOUT_EGL(report);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->Count("merge", true), 1);
  EXPECT_EQ(report->Count("merge", false), 0);
  EXPECT_EQ(report->Count("loop_closure", false), 0);
  EXPECT_TRUE(report->reachable_maps_missed.empty());
  for (const JudgedEvent& e : report->events) {
    if (e.kind != "merge") continue;
    // PSM's own target is 2 cm / 0.5 degrees per match; the merge transform
    // carries that error to the far end of the map (about 10 m): 0.1 m, 1 deg.
    EXPECT_LT(e.transform_error_m, 0.1);
    EXPECT_LT(e.transform_error_deg, 1.0);
  }
  // The merged map is consistent with ground truth (Birk & Carpin omega near 1
  // for centimetre-level pose errors at 5 cm cells).
  EXPECT_LT(report->map_rms_error_m, 0.05);
  EXPECT_GT(report->acceptance_index, 0.97);
  // What it wrote: a result file with the documented fields, the saved map of
  // the earlier run (reloadable), and the report.
  std::ifstream in(out + "/result.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* k : {"loop_closures", "false_loop_closures", "merges", "false_merges", "missed_merges"}) {
    EXPECT_TRUE(j.at(k).is_number_integer()) << k;
  }
  EXPECT_TRUE(j.at("wall_seconds").is_number_float());
  EXPECT_EQ(j.at("merges"), 1);
  EXPECT_TRUE(nav::LoadMap(out + "/maps/G15-partial.ommap").ok());
  EXPECT_TRUE(std::filesystem::exists(out + "/report.html"));
}

// Any world: the planned-tour scenario on a procedural floor that is in no
// file of the repository (seed 1234 of the generator, not the file's 77).
TEST(MergeScenario, PlannedToursMergeInAGeneratedWorld) {
  auto report = RunBuiltIn("generated-tour.yaml", testing::TempDir() + "/merge_generated", "generated:1234");
  SKIP_WITHOUT_EGL(report);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->Count("merge", true), 1);
  EXPECT_EQ(report->Count("merge", false), 0);
  EXPECT_EQ(report->Count("loop_closure", false), 0);
  for (const JudgedEvent& e : report->events) {
    if (e.kind != "merge") continue;
    EXPECT_LT(e.transform_error_m, 0.1);  // as above: PSM's 2 cm / 0.5 deg over ~10 m
    EXPECT_LT(e.transform_error_deg, 1.0);
  }
  EXPECT_LT(report->map_rms_error_m, 0.05);
}

}  // namespace
}  // namespace omnimerge::app
