// The procedural floor generator: deterministic per seed, distinct across
// seeds, every world valid (the checks of `world check`, through a YAML round
// trip) and connected except the rooms behind closed doors.
#include "worlds/generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "worlds/world_loader.h"

namespace omnimerge::worlds {
namespace {

TEST(Generator, SameSeedSameWorld) {
  const GeneratorOptions o;
  Result<World> a = GenerateFloor(o, 42), b = GenerateFloor(o, 42);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(WorldHash(*a), WorldHash(*b));
  EXPECT_EQ(WorldToYaml(*a), WorldToYaml(*b));
}

TEST(Generator, DifferentSeedsDifferentWorlds) {
  std::set<uint64_t> hashes;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    Result<World> w = GenerateFloor({}, seed);
    ASSERT_TRUE(w.ok()) << w.status().message();
    hashes.insert(WorldHash(*w));
  }
  EXPECT_EQ(hashes.size(), 10u);
}

TEST(Generator, OptionsAreValidated) {
  GeneratorOptions o;
  o.rooms = 0;
  EXPECT_FALSE(GenerateFloor(o, 1).ok());
  o = {};
  o.door_width_m = 0.5;  // narrower than the robot
  EXPECT_FALSE(GenerateFloor(o, 1).ok());
}

// Every generated world passes CheckWorld, reads back from its own YAML
// through the file loader (all `world check` checks) to the same world, and
// a robot of the configured radius reaches exactly the rooms with open doors.
TEST(Generator, EveryWorldValidAndConnected) {
  GeneratorOptions o;
  o.closed_door_probability = 0.3;  // exercise sealed rooms often
  int closed_rooms = 0;
  for (uint64_t seed = 100; seed < 112; ++seed) {
    o.rooms = 2 + static_cast<int>(seed % 7);
    Result<World> w = GenerateFloor(o, seed);
    ASSERT_TRUE(w.ok()) << w.status().message();
    EXPECT_TRUE(CheckWorld(*w).empty()) << "seed " << seed;
    const std::string yaml = WorldToYaml(*w);
    Result<World> back = ParseWorld(yaml, "generated.yaml");
    ASSERT_TRUE(back.ok()) << "seed " << seed << ": " << back.status().message();
    EXPECT_EQ(WorldToYaml(*back), yaml) << "seed " << seed;
    EXPECT_EQ(static_cast<int>(w->regions.size()), o.rooms + 1);

    const NamedPose* start = w->FindStartPose("corridor");
    ASSERT_NE(start, nullptr);
    const std::vector<std::string> reached =
        ReachableRegions(*w, {start->X_WB.x, start->X_WB.y}, o.robot_radius_m);
    for (const Door& d : w->doors) {
      if (d.wall.find("corridor wall") == std::string::npos) continue;
      const bool got = std::find(reached.begin(), reached.end(), d.name) != reached.end();
      EXPECT_EQ(got, d.open) << "seed " << seed << " " << d.name;
      closed_rooms += d.open ? 0 : 1;
    }
  }
  EXPECT_GT(closed_rooms, 0);  // the sealed-room case was exercised
}

}  // namespace
}  // namespace omnimerge::worlds
