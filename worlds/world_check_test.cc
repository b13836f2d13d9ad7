// `omnimerge world check` defects: every class is rejected with file:line.
// The CLI calls LoadWorld(), so these tests go through the same path with
// the file written to a temporary folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "worlds/world_loader.h"

namespace omnimerge::worlds {
namespace {

namespace fs = std::filesystem;

class WorldCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("omnimerge-world-check-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Loads `text` and expects an error at `line` whose message contains `what`.
  void ExpectDefect(const std::string& text, int line, const std::string& what) {
    const std::string path = Write("w.yaml", text);
    Result<World> w = LoadWorldFile(path);
    ASSERT_FALSE(w.ok()) << "accepted:\n" << text;
    const std::string msg = w.status().message();
    EXPECT_EQ(msg.rfind(path + ":" + std::to_string(line) + ":", 0), 0u) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
  fs::path dir_;
};

// A valid world; each test breaks one line of it.
const char* kHeader =
    "version: 1\n"                                                      // 1
    "name: t\n"                                                         // 2
    "materials:\n"                                                      // 3
    "  - {name: red, color: [1, 0, 0]}\n";                              // 4
const char* kWalls =
    "walls:\n"                                                          // 5
    "  - {name: a, points: [[0, 0], [4, 0], [4, 3], [0, 3]], closed: true, material: red}\n";  // 6

TEST_F(WorldCheck, ValidWorldLoads) {
  const std::string path = Write("ok.yaml", std::string(kHeader) + kWalls +
                                                "doors:\n  - {center: [2, 0], width: 0.9}\n");
  Result<World> w = LoadWorldFile(path);
  ASSERT_TRUE(w.ok()) << w.status().message();
  EXPECT_EQ(w->doors.size(), 1u);
}

TEST_F(WorldCheck, MalformedYaml) {
  ExpectDefect(std::string(kHeader) + "walls:\n  - {name: a, points: [[0, 0], [4, 0]]}}\n", 6,
               "malformed YAML");
  // An unclosed list: yaml-cpp reports it where the file ends (line 7).
  ExpectDefect(std::string(kHeader) + "walls:\n  - {name: a, points: [[0, 0], [4, 0]\n", 7,
               "malformed YAML");
}

TEST_F(WorldCheck, UnknownKey) {
  ExpectDefect(std::string(kHeader) + "walls:\n  - {name: a, pionts: [[0, 0], [4, 0]]}\n", 6,
               "unknown key 'walls[0].pionts'");
}

TEST_F(WorldCheck, UnknownTopLevelKey) {
  ExpectDefect(std::string(kHeader) + kWalls + "furnitrue: []\n", 7, "unknown key 'furnitrue'");
}

TEST_F(WorldCheck, WrongOrMissingVersion) {
  ExpectDefect("version: 2\nname: t\n", 1, "version '2' is not supported");
  ExpectDefect("name: t\nwalls: []\n", 1, "missing 'version: 1'");
}

TEST_F(WorldCheck, NaN) {
  ExpectDefect(std::string(kHeader) + "walls:\n  - {name: a, points: [[0, 0], [.nan, 0]]}\n", 6,
               "finite");
  ExpectDefect(std::string(kHeader) + kWalls + "start_poses:\n  - {name: s, pose: [1, .inf, 0]}\n", 8,
               "finite");
}

TEST_F(WorldCheck, DegenerateWall) {
  ExpectDefect(std::string(kHeader) + "walls:\n  - {name: a, points: [[1, 1]]}\n", 6,
               "wall 'a' has 1 point, needs 2");
  ExpectDefect(std::string(kHeader) + "walls:\n  - {name: a, points: [[0, 0], [2, 0], [2, 0], [2, 3]]}\n",
               6, "zero length");
}

TEST_F(WorldCheck, SelfIntersectingWall) {
  // A bow tie: segments 0 and 2 cross.
  ExpectDefect(std::string(kHeader) +
                   "walls:\n  - {name: a, points: [[0, 0], [4, 3], [4, 0], [0, 3]]}\n",
               6, "self-intersecting");
  // Folding back onto itself.
  ExpectDefect(std::string(kHeader) + "walls:\n  - {name: a, points: [[0, 0], [4, 0], [2, 0]]}\n", 6,
               "self-intersecting");
}

TEST_F(WorldCheck, DoorNotOnAWall) {
  ExpectDefect(std::string(kHeader) + kWalls + "doors:\n  - {name: d, center: [2, 1.5]}\n", 8,
               "door 'd' at (2, 1.5) (width 0.9 m) is not on a wall");
  // On the wall line but hanging over its corner.
  ExpectDefect(std::string(kHeader) + kWalls + "doors:\n  - {name: d, center: [3.8, 0], width: 0.9}\n",
               8, "not on a wall");
  // Naming a wall it is not on.
  ExpectDefect(std::string(kHeader) + kWalls +
                   "  - {name: b, points: [[10, 0], [12, 0]]}\n"
                   "doors:\n  - {name: d, wall: b, center: [2, 0]}\n",
               9, "not on a wall named 'b'");
}

TEST_F(WorldCheck, MissingOrUnreadableMesh) {
  ExpectDefect(std::string(kHeader) + kWalls +
                   "furniture:\n  - {name: m, shape: mesh, mesh: nowhere.obj}\n",
               8, "does not exist");
  Write("garbage.stl", "this is not a mesh\n\x01\x02\x03");
  ExpectDefect(std::string(kHeader) + kWalls +
                   "furniture:\n  - {name: m, shape: mesh, mesh: garbage.stl}\n",
               8, "unreadable");
}

TEST_F(WorldCheck, UnknownMaterialAndDuplicates) {
  ExpectDefect(std::string(kHeader) + "walls:\n  - {points: [[0, 0], [4, 0]], material: blue}\n", 6,
               "unknown material 'blue'");
  ExpectDefect(std::string(kHeader) + kWalls +
                   "regions:\n  - {name: r, polygon: [[0, 0], [1, 0], [1, 1]]}\n"
                   "  - {name: r, polygon: [[2, 0], [3, 0], [3, 1]]}\n",
               9, "duplicate region name 'r'");
}

TEST_F(WorldCheck, StartPoseInsideASolid) {
  ExpectDefect(std::string(kHeader) + kWalls +
                   "furniture:\n  - {shape: box, pose: [2, 1.5, 0], size: [1, 1, 1]}\n"
                   "start_poses:\n  - {name: s, pose: [2, 1.5, 0]}\n",
               10, "inside a solid");
}

TEST_F(WorldCheck, WrongType) {
  ExpectDefect(std::string(kHeader) + "wall_height: tall\n", 5, "expected a number");
}

// `world check` prints every defect, each with its own line.
TEST_F(WorldCheck, EveryDefectIsListed) {
  const std::string path = Write("w.yaml", std::string(kHeader) + kWalls +
                                               "doors:\n  - {name: d, center: [2, 1.5]}\n"
                                               "furniture:\n  - {name: m, shape: mesh, mesh: none.obj}\n");
  std::vector<std::string> defects;
  ASSERT_FALSE(LoadWorldFile(path, &defects).ok());
  ASSERT_EQ(defects.size(), 2u);
  EXPECT_EQ(defects[0].rfind(path + ":10:", 0), 0u) << defects[0];  // the mesh
  EXPECT_EQ(defects[1].rfind(path + ":8:", 0), 0u) << defects[1];   // the door
}

TEST(WorldLoad, UnknownBuiltinNameListsTheBuiltins) {
  Result<World> w = LoadWorld("no-such-world");
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.status().message().find("floor"), std::string::npos) << w.status().message();
}

}  // namespace
}  // namespace omnimerge::worlds
