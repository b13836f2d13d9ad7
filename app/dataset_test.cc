// Synthetic multi-map merge tests end to end, through the command line:
// `generate` drives K overlapping partial runs in a world and saves their maps
// with ground truth; `merge` merges them offline through the online merging
// system; `sweep` shards run under GNU parallel and `summarize` aggregates.
#include <gtest/gtest.h>

#include "app/exec_for_tests.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

using omnimerge::app::testing::Exec;
using omnimerge::app::testing::Outcome;

const std::string kBin = OMNIMERGE_BIN;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// Two runs sharing 40 % of their length must merge once, correctly. The
// transform tolerance: PSM's target is 2 cm / 0.5 degrees per match, and the
// transform carries that error across a map of about 15 m: 0.1 m, 1 degree
// (as tests/merge_scenario_test.cc). The merged map stays centimetre-level.
void ExpectOneGoodMerge(const std::string& world, int seed) {
  const std::string dir = testing::TempDir() + "/dataset-" + std::to_string(seed);
  std::filesystem::remove_all(dir);
  const Outcome g = Exec(kBin + " generate --world " + world + " --runs 2 --overlap 0.4 --seed " +
                         std::to_string(seed) + " --max-tour 30 --out " + dir);
  if (g.code != 0 && g.out.find("EGL") != std::string::npos) GTEST_SKIP() << "no EGL here: " << g.out;
  ASSERT_EQ(g.code, 0) << g.out;
  const nlohmann::json d = ReadJson(dir + "/dataset.json");
  EXPECT_EQ(d.at("version"), 1);
  ASSERT_EQ(d.at("runs").size(), 2u);
  ASSERT_EQ(d.at("pairs").size(), 1u);
  // The runs share part of the tour, so part of run 2's references lie
  // within 0.5 m of run 1's (more than nothing, less than everything).
  const double measured = d["pairs"][0].at("measured_overlap");
  EXPECT_GT(measured, 0.1) << world;
  EXPECT_LT(measured, 1.0) << world;
  for (const auto& r : d["runs"]) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + r.at("map").get<std::string>()));
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + r.at("log").get<std::string>()));
  }
  const Outcome m = Exec(kBin + " merge --maps " + dir + "/maps/run-1.ommap " + dir + "/maps/run-2.ommap --out " +
                         dir + "/merge --json");
  ASSERT_EQ(m.code, 0) << m.out;
  const nlohmann::json r = ReadJson(dir + "/merge/result.json");
  EXPECT_EQ(r.at("version"), 1);
  EXPECT_EQ(r.at("merges"), 1) << m.out;
  EXPECT_EQ(r.at("false_merges"), 0) << m.out;
  EXPECT_EQ(r.at("missed_merges"), 0) << m.out;
  EXPECT_DOUBLE_EQ(r.at("overlap").get<double>(), 0.4);
  for (const auto& e : r["details"]["events"]) {
    EXPECT_TRUE(e.at("correct").get<bool>());
    EXPECT_LT(e.at("transform_error_m").get<double>(), 0.1) << world;
    EXPECT_LT(e.at("transform_error_deg").get<double>(), 1.0) << world;
  }
  ASSERT_EQ(r["details"]["groups"].size(), 1u);
  const auto& group = r["details"]["groups"][0];
  EXPECT_EQ(group.at("members").size(), 2u);
  EXPECT_LT(group.at("map_rms_error_m").get<double>(), 0.05);
  EXPECT_TRUE(std::filesystem::exists(dir + "/merge/" + group.at("map").get<std::string>()));
}

TEST(Dataset, TwoRunsOfTheBuiltInFloorMergeOnce) { ExpectOneGoodMerge("floor", 5); }

// A world that is in no file of the repository: drawn by the generator.
TEST(Dataset, TwoRunsOfAGeneratedFloorMergeOnce) { ExpectOneGoodMerge("generated:4242", 8); }

TEST(Dataset, BadArgumentsAreClearErrors) {
  const std::string dir = testing::TempDir() + "/dataset-bad";
  Outcome o = Exec(kBin + " generate --runs 0 --out " + dir);
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.out.find("--runs"), std::string::npos) << o.out;
  o = Exec(kBin + " generate --overlap 1.5 --out " + dir);
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.out.find("--overlap"), std::string::npos) << o.out;
  o = Exec(kBin + " generate --world generated:abc --out " + dir);
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.out.find("generated:<seed>"), std::string::npos) << o.out;
  std::filesystem::create_directories(dir);
  { std::ofstream(dir + "/junk.ommap") << "not a map"; }
  o = Exec(kBin + " merge --maps " + dir + "/junk.ommap " + dir + "/junk.ommap --out " + dir + "/m");
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.out.find("junk.ommap"), std::string::npos) << o.out;
}

// The shards of a sweep are independent processes: GNU parallel (Debian's
// `parallel`, installed by scripts/install-deps) runs two at once and
// summarize sees every seed once.
TEST(Sweep, GnuParallelRunsTheShards) {
  const std::string dir = testing::TempDir() + "/sweep-parallel";
  std::filesystem::remove_all(dir);
  const std::string scenario = std::string(OMNIMERGE_SOURCE_DIR) + "/scenarios/seed000-exp1.yaml";
  const Outcome p = Exec("parallel --will-cite -j 2 " + kBin + " sweep " + scenario + " --seeds 1:2 --shard {}/2 --out " +
                         dir + " ::: 0 1");
  if (p.code != 0 && p.out.find("EGL") != std::string::npos) GTEST_SKIP() << "no EGL here: " << p.out;
  ASSERT_EQ(p.code, 0) << p.out;
  EXPECT_TRUE(std::filesystem::exists(dir + "/seed-1/result.json"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/seed-2/result.json"));
  const Outcome s = Exec(kBin + " summarize " + dir + " --json");
  ASSERT_EQ(s.code, 0) << s.out;
  const nlohmann::json j = ReadJson(dir + "/summary.json");
  EXPECT_EQ(j.at("runs"), 2);
  // The summary is the sum of the seeds' own results.
  int merges = 0, false_merges = 0, missed = 0;
  for (const char* seed : {"/seed-1", "/seed-2"}) {
    const nlohmann::json r = ReadJson(dir + seed + "/result.json");
    merges += r.at("merges").get<int>();
    false_merges += r.at("false_merges").get<int>();
    missed += r.at("missed_merges").get<int>();
  }
  EXPECT_EQ(j.at("merges"), merges);
  EXPECT_EQ(j.at("false_merges"), false_merges);
  EXPECT_EQ(j.at("missed_merges"), missed);
}

}  // namespace

namespace {

// summarize groups merge results by the overlap of the dataset they came from:
// success = correct / (correct + missed), false-merge rate = false / merges.
TEST(Summarize, GroupsMergeResultsByOverlap) {
  const std::string dir = testing::TempDir() + "/summarize-overlap";
  std::filesystem::remove_all(dir);
  const struct { const char* name; double overlap; int merges, false_merges, missed; } rows[] = {
      {"a", 0.2, 1, 0, 1}, {"b", 0.2, 1, 0, 0}, {"c", 0.5, 2, 1, 0}};
  for (const auto& r : rows) {
    std::filesystem::create_directories(dir + "/" + r.name);
    std::ofstream(dir + "/" + r.name + "/result.json")
        << nlohmann::json{{"version", 1}, {"kind", "merge"}, {"overlap", r.overlap}, {"merges", r.merges},
                          {"false_merges", r.false_merges}, {"missed_merges", r.missed}, {"wall_seconds", 1.0}}
               .dump();
  }
  const Outcome s = Exec(kBin + " summarize " + dir + " --json");
  ASSERT_EQ(s.code, 0) << s.out;
  const nlohmann::json j = ReadJson(dir + "/summary.json");
  ASSERT_EQ(j.at("by_overlap").size(), 2u);
  const auto& low = j["by_overlap"][0];
  const auto& high = j["by_overlap"][1];
  EXPECT_DOUBLE_EQ(low.at("overlap").get<double>(), 0.2);
  EXPECT_EQ(low.at("runs"), 2);
  EXPECT_NEAR(low.at("merge_success_rate").get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(low.at("false_merge_rate").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(high.at("merge_success_rate").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(high.at("false_merge_rate").get<double>(), 0.5);
  EXPECT_TRUE(std::filesystem::exists(dir + "/summary.png"));
}

}  // namespace
