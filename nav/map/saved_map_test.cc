#include "nav/map/saved_map.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "robot/file_io.h"

namespace omnimerge::nav {
namespace {

SavedMap MakeMap(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> range(0.1f, 4.0f);
  SavedMap m;
  m.name = "lab G15, run " + std::to_string(seed);
  m.state = Eigen::VectorXd::Zero(3 + 3 * n);
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(3 + 3 * n, 3 + 3 * n);
  m.covariance = A * A.transpose();
  m.covariance = 0.5 * (m.covariance + m.covariance.transpose());
  for (int i = 0; i < n; ++i) {
    SavedReference ref;
    ref.stamp = Time::FromSeconds(i * 1.5);
    ref.X_MR = {0.7 * i, 0.1 * i, 0.05 * i};
    for (const char* id : {"laser_front", "laser_rear"}) {
      LaserScan s;
      s.stamp = ref.stamp;
      s.X_BL = {0.17, 0, 0};
      s.angle_min = -2.09f;
      s.angle_increment = 0.0061f;
      s.range_max = 4;
      for (int k = 0; k < 682; ++k) s.ranges.push_back(k % 13 ? range(rng) : LaserScan::kNoReturn);
      ref.sensor_ids.push_back(id);
      ref.scans.push_back(s);
    }
    m.references.push_back(ref);
    m.state.segment<3>(3 + 3 * i) << ref.X_MR.x, ref.X_MR.y, ref.X_MR.theta;
    if (i > 0) m.edges.emplace_back(i - 1, i);
  }
  m.place_database = {1, 2, 3, 4, 5};
  m.shifted_signatures = {9, 8, 7};
  m.picture = {4, 3, 0.05, -1, -2, std::vector<uint8_t>(12, 200)};
  m.ground_truth_X_WR = std::vector<Pose2>(n, Pose2{1, 2, 3});
  return m;
}

TEST(SavedMap, RoundTripsExactly) {
  const SavedMap m = MakeMap(5, 1);
  const std::string path = testing::TempDir() + "/round.ommap";
  ASSERT_TRUE(SaveMap(m, path).ok());
  auto back = LoadMap(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->name, m.name);
  EXPECT_EQ(back->references, m.references);
  EXPECT_EQ(back->state, m.state);
  EXPECT_EQ(back->covariance, m.covariance);
  EXPECT_EQ(back->edges, m.edges);
  EXPECT_EQ(back->place_database, m.place_database);
  EXPECT_EQ(back->shifted_signatures, m.shifted_signatures);
  EXPECT_EQ(back->picture, m.picture);
  EXPECT_EQ(back->ground_truth_X_WR, m.ground_truth_X_WR);
}

TEST(SavedMap, EveryTruncationAndFlipIsAClearError) {
  const std::vector<uint8_t> bytes = EncodeMap(MakeMap(3, 2));
  for (size_t cut = 0; cut < bytes.size(); cut += 97) {
    auto r = DecodeMap(std::span(bytes.data(), cut), "m.ommap");
    ASSERT_FALSE(r.ok()) << "cut at " << cut;
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
    EXPECT_EQ(r.status().message().rfind("m.ommap: ", 0), 0u) << r.status().message();
  }
  for (size_t at = 16; at < bytes.size(); at += 131) {
    std::vector<uint8_t> bad = bytes;
    bad[at] ^= 0x10;
    EXPECT_FALSE(DecodeMap(bad, "m.ommap").ok()) << "flip at " << at;
  }
}

TEST(SavedMap, NewerVersionAndForeignFilesAreRejected) {
  std::vector<uint8_t> bytes = EncodeMap(MakeMap(2, 3));
  bytes[8] = 2;
  auto r = DecodeMap(bytes, "new.ommap");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("version 2 is not supported"), std::string::npos);
  const std::string text = "OMNILOG\n not a map";
  auto f = DecodeMap(std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()), "x");
  EXPECT_NE(f.status().message().find("not an omnimerge map"), std::string::npos);
  EXPECT_EQ(LoadMap("/nonexistent/map.ommap").status().code(), StatusCode::kNotFound);
}

// Found by nav/fuzz/map_fuzz.cc: a reference count of 2^24 in a section of
// a few bytes made the decoder allocate 2 GB before it found the section
// short. Counts the section cannot hold are refused first; so are scans
// whose geometry is NaN.
TEST(SavedMap, CountsPastTheSectionAndNonFiniteScansAreClearErrors) {
  std::vector<uint8_t> bytes = EncodeMap(MakeMap(2, 5));
  uint64_t meta_len = 0;
  std::memcpy(&meta_len, &bytes[16 + 4], 8);
  const size_t refs = 16 + 12 + meta_len + 4;  // REFS: tag, length, body, crc
  uint64_t refs_len = 0;
  std::memcpy(&refs_len, &bytes[refs + 4], 8);
  const uint32_t huge = 1u << 24;
  std::memcpy(&bytes[refs + 12], &huge, 4);
  const uint32_t crc = Crc32(std::span(&bytes[refs + 12], refs_len));
  std::memcpy(&bytes[refs + 12 + refs_len], &crc, 4);
  auto r = DecodeMap(bytes, "huge.ommap");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("REFS: reference count is missing or more than the section holds"),
            std::string::npos) << r.status().message();

  SavedMap m = MakeMap(2, 6);
  m.references[1].scans[0].X_BL.theta = std::numeric_limits<double>::quiet_NaN();
  auto nan = DecodeMap(EncodeMap(m), "nan.ommap");
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("scan 0 of reference 1"), std::string::npos) << nan.status().message();
}

TEST(SavedMap, InconsistentMapsAreNotSaved) {
  SavedMap m = MakeMap(3, 4);
  m.edges.emplace_back(0, 7);
  EXPECT_FALSE(SaveMap(m, testing::TempDir() + "/bad.ommap").ok());
  m = MakeMap(3, 4);
  m.state.conservativeResize(8);
  EXPECT_FALSE(m.Validate().ok());
  EXPECT_FALSE(std::filesystem::exists(testing::TempDir() + "/bad.ommap"));
}

}  // namespace
}  // namespace omnimerge::nav
