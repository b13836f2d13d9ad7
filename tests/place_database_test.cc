// Signature database: incremental add, query, persistence (nav/place/signature_database.h).
#include <gtest/gtest.h>

#include <random>

#include "nav/place/signature_database.h"
#include "robot/file_io.h"
#include "tests/place_test_util.h"

namespace omnimerge::nav {
namespace {

using place_test::RandomSignature;

SignatureDatabase MakeDb(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  SignatureDatabase db;
  for (int i = 0; i < n; ++i) EXPECT_EQ(db.Add(RandomSignature(rng, i != 3), 1000 + i), i);
  return db;
}

TEST(PlaceDatabase, QueryFindsAPlantedSignatureAtItsShift) {
  SignatureDatabase db = MakeDb(200, 5);
  std::mt19937_64 rng(9);
  ShiftedSignatures q;
  for (int s = 0; s < 36; ++s) q.shifted.push_back(RandomSignature(rng));
  for (auto& s : q.shifted) s.dc = q.shifted[0].dc;
  HaarSignature planted = q.shifted[17];
  const int idx = db.Add(planted, 42);
  const auto m = db.Query(q, HaarWeights::Table1());
  ASSERT_EQ(m.size(), 201u);
  EXPECT_EQ(m[idx].shift, 17);
  EXPECT_EQ(m[idx].label, 42);
  for (const PlaceMatch& x : m) {
    if (x.index != idx) {
      EXPECT_GT(x.score, m[idx].score + 50);  // ~12 sigma of chance agreement
    }
  }
  const auto part = db.Query(q, HaarWeights::Table1(), ScorerKind::kAuto, 190, 11);
  ASSERT_EQ(part.size(), 11u);
  EXPECT_EQ(part.back().index, idx);
  EXPECT_EQ(part.back().score, m[idx].score);
}

TEST(PlaceDatabase, SaveLoadRoundTrip) {
  const SignatureDatabase db = MakeDb(25, 1);
  const std::string path = ::testing::TempDir() + "/place.omplace";
  ASSERT_TRUE(db.Save(path).ok());
  const auto back = SignatureDatabase::Load(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), db.size());
  for (int i = 0; i < 25; ++i) {
    EXPECT_EQ(back->Get(i), db.Get(i));
    EXPECT_EQ(back->label(i), db.label(i));
  }
  const auto empty = SignatureDatabase::Deserialize(SignatureDatabase().Serialize(), "empty");
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->size(), 0u);
}

TEST(PlaceDatabase, TruncatedForeignAndCorruptFilesAreClearErrors) {
  const std::vector<uint8_t> good = MakeDb(4, 2).Serialize();
  auto truncated = good;
  truncated.resize(good.size() - 100);
  auto r = SignatureDatabase::Deserialize(truncated, "t.omplace");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("truncated"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("t.omplace"), std::string::npos);

  const std::string text = "P6\n512 128\n255\n";
  r = SignatureDatabase::Deserialize(std::vector<uint8_t>(text.begin(), text.end()), "f.ppm");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not an omnimerge place database"), std::string::npos);

  auto corrupt = good;
  corrupt[100] ^= 0x10;
  r = SignatureDatabase::Deserialize(corrupt, "c");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("checksum"), std::string::npos);

  auto future = good;
  future[8] = 2;  // version
  r = SignatureDatabase::Deserialize(future, "v");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("version 2"), std::string::npos);

  auto header_only = good;
  header_only.resize(10);
  EXPECT_FALSE(SignatureDatabase::Deserialize(header_only, "h").ok());
  EXPECT_EQ(SignatureDatabase::Load(::testing::TempDir() + "/missing.omplace").status().code(),
            StatusCode::kNotFound);
}

}  // namespace
}  // namespace omnimerge::nav
