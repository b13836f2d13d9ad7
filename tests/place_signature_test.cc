// Haar signatures and the Eq. (1) score (nav/place/haar_signature.h, haar_score.h).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "nav/place/haar_score.h"
#include "nav/place/haar_signature.h"
#include "nav/place/signature_database.h"
#include "robot/file_io.h"
#include "tests/place_test_util.h"

namespace omnimerge::nav {
namespace {

using place_test::LoadLip6;
using place_test::Lip6Panorama;
using place_test::RandomSignature;
using place_test::RollRight;

TEST(PlaceHaar, TransformIsOrthonormalWithDcAtOrigin) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> v(512), scratch;
  double energy = 0, sum = 0;
  for (double& x : v) {
    x = g(rng);
    energy += x * x;
    sum += x;
  }
  HaarTransform1d(v.data(), 512, 1, scratch);
  double energy_t = 0;
  for (double x : v) energy_t += x * x;
  EXPECT_NEAR(energy_t, energy, 1e-9 * energy);      // Parseval: orthonormal
  EXPECT_NEAR(v[0], sum / std::sqrt(512.0), 1e-12);  // DC = sum / sqrt(n)
  // A step between the halves is all in coefficient 1 (coarsest detail).
  std::vector<double> step(512, 1.0);
  for (int i = 256; i < 512; ++i) step[i] = -1.0;
  HaarTransform1d(step.data(), 512, 1, scratch);
  EXPECT_NEAR(step[1], 512 / std::sqrt(512.0), 1e-9);
  for (int i = 2; i < 512; ++i) EXPECT_NEAR(step[i], 0.0, 1e-12) << i;
}

TEST(PlaceHaar, FastShiftedSignaturesEqualTheFullTransform) {
  const auto prepared = PreparePanorama(Lip6Panorama(0));
  ASSERT_TRUE(prepared.ok()) << prepared.status().message();
  for (int s : {0, 1, 7, 18, 35}) {
    const HaarSignature fast = ComputeSignature(*prepared, s);
    const HaarSignature direct = ComputeSignatureDirect(*prepared, s);
    EXPECT_EQ(fast.bits, direct.bits) << "shift " << s;
    for (int c = 0; c < kChannels; ++c) EXPECT_NEAR(fast.dc[c], direct.dc[c], 1e-6);
  }
}

TEST(PlaceHaar, DcIsTheChannelMeanAndShiftInvariant) {
  const cv::Mat img = LoadLip6(10);
  const auto p = PreparePanorama(img);
  ASSERT_TRUE(p.ok());
  cv::Mat rgb;
  cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB);
  const cv::Scalar m = cv::mean(rgb);
  const double y = (0.299 * m[0] + 0.587 * m[1] + 0.114 * m[2]) / 255.0;
  const auto sigs = ComputeShiftedSignatures(*p);
  ASSERT_EQ(sigs.shifted.size(), 36u);
  // Area resizing keeps the mean to within rounding of the float pipeline.
  EXPECT_NEAR(sigs.shifted[0].dc[0], y, 2e-3);
  for (const HaarSignature& s : sigs.shifted) EXPECT_EQ(s.dc, sigs.shifted[0].dc);
}

TEST(PlaceHaar, BadPanoramasAreClearErrors) {
  const cv::Mat black(128, 512, CV_8UC3, cv::Scalar(0, 0, 0));
  auto r = ComputeShiftedSignatures(black);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("black"), std::string::npos) << r.status().message();
  const cv::Mat grey_flat(100, 400, CV_8UC1, cv::Scalar(128));
  r = ComputeShiftedSignatures(grey_flat);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("constant"), std::string::npos);
  EXPECT_FALSE(ComputeShiftedSignatures(cv::Mat()).ok());
  EXPECT_FALSE(ComputeShiftedSignatures(cv::Mat(10, 10, CV_32FC3, cv::Scalar(0.5))).ok());
  std::vector<uint8_t> bytes(10 * 20 * 3, 7);
  PanoramaView v{bytes, 20, 10, 3};
  v.pixels = std::span<const uint8_t>(bytes.data(), bytes.size() - 1);
  r = ComputeShiftedSignatures(v);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("needs 600 bytes, got 599"), std::string::npos)
      << r.status().message();
  v = PanoramaView{bytes, 20, 10, 2};
  EXPECT_FALSE(ComputeShiftedSignatures(v).ok());
  v = PanoramaView{bytes, 0, 10, 3};
  EXPECT_FALSE(ComputeShiftedSignatures(v).ok());
  EXPECT_FALSE(ComputeShiftedSignatures(LoadLip6(0), 37).ok());
}

TEST(PlaceHaar, RawBytesAndCvMatGiveTheSameSignature) {
  const cv::Mat bgr = LoadLip6(20);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const PanoramaView view{std::span<const uint8_t>(rgb.data, rgb.total() * 3), rgb.cols, rgb.rows, 3,
                          PixelOrder::kRgb};
  const auto a = ComputeShiftedSignatures(view, 1);
  const auto b = ComputeShiftedSignatures(bgr, 1);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->shifted[0], b->shifted[0]);
}

TEST(PlaceHaar, GreyPanoramasScoreLuminanceOnly) {
  cv::Mat grey;
  cv::cvtColor(LoadLip6(30), grey, cv::COLOR_BGR2GRAY);
  const auto g = ComputeShiftedSignatures(grey, 1);
  ASSERT_TRUE(g.ok());
  EXPECT_FALSE(g->shifted[0].colour);
  cv::Mat grey3;
  cv::cvtColor(grey, grey3, cv::COLOR_GRAY2BGR);  // grey stored as colour is grey too
  const auto g3 = ComputeShiftedSignatures(grey3, 1);
  ASSERT_TRUE(g3.ok());
  EXPECT_FALSE(g3->shifted[0].colour);
  const auto c = ComputeShiftedSignatures(LoadLip6(30), 1);
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->shifted[0].colour);
  // Grey against colour: Y terms only (Table 1 Y weights sum to 82.0 for all agreeing).
  const HaarWeights w = HaarWeights::Table1();
  const double s = ScoreNaive(g->shifted[0], c->shifted[0], w);
  EXPECT_LT(s, 0.0);
  EXPECT_GT(s, -82.0);
}

TEST(PlaceScore, PopcountKernelsEqualTheNaiveEquation) {
  std::mt19937_64 rng(11);
  const HaarWeights w = HaarWeights::Table1();
  SignatureDatabase db;
  for (int i = 0; i < 40; ++i) db.Add(RandomSignature(rng, i % 5 != 0), i);
  ShiftedSignatures q;
  for (int s = 0; s < 36; ++s) q.shifted.push_back(RandomSignature(rng));
  for (auto& s : q.shifted) s.dc = q.shifted[0].dc;  // shifts share the DC
  const auto naive = db.Query(q, w, ScorerKind::kNaive);
  for (ScorerKind k : {ScorerKind::kPopcount, ScorerKind::kAvx512, ScorerKind::kAuto}) {
    const auto fast = db.Query(q, w, k);
    ASSERT_EQ(fast.size(), naive.size());
    for (size_t i = 0; i < naive.size(); ++i) {
      // float accumulation of at most ~330 score units: 1e-3 is generous.
      EXPECT_NEAR(fast[i].score, naive[i].score, 1e-3) << ScorerName(k) << " entry " << i;
      EXPECT_EQ(fast[i].shift, naive[i].shift) << ScorerName(k) << " entry " << i;
    }
  }
  const LaneScorer ls(w);
  for (int i = 0; i < 40; ++i) {
    EXPECT_NEAR(ls.Score(q.shifted[3], db.Get(i)), ScoreNaive(q.shifted[3], db.Get(i), w), 1e-3);
  }
}

TEST(PlaceScore, RandomSignaturesScoreAtHalfAgreement) {
  // Independent signs agree with probability 1/2, so E[score] = -1/2 sum_cb w_cb n_b
  // - E[DC term]; with DC equal the spread is sqrt(sum w^2 n / 4).
  std::mt19937_64 rng(3);
  const HaarWeights w = HaarWeights::Table1();
  double all = 0, var = 0;
  for (int c = 0; c < kChannels; ++c) {
    for (int b = 1; b < kNumBins; ++b) {
      all += w.w[c][b] * kBinCounts[b];
      var += w.w[c][b] * w.w[c][b] * kBinCounts[b] / 4.0;
    }
  }
  const int n = 400;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    HaarSignature a = RandomSignature(rng), b = RandomSignature(rng);
    b.dc = a.dc;
    sum += ScoreNaive(a, b, w);
  }
  EXPECT_NEAR(sum / n, -all / 2, 3 * std::sqrt(var / n));
  EXPECT_NEAR(-all / 2, -161.8, 0.1);  // the seeds' "unrelated" range starts here
}

TEST(PlaceScore, TheSameImageScoresFarBelowTheThreshold) {
  const auto a = ComputeShiftedSignatures(LoadLip6(40), 1);
  const auto b = ComputeShiftedSignatures(LoadLip6(140), 1);
  ASSERT_TRUE(a.ok() && b.ok());
  const HaarWeights w = HaarWeights::Table1();
  double all = 0;
  for (int c = 0; c < kChannels; ++c)
    for (int bin = 1; bin < kNumBins; ++bin) all += w.w[c][bin] * kBinCounts[bin];
  EXPECT_NEAR(ScoreNaive(a->shifted[0], a->shifted[0], w), -all, 1e-9);  // every sign agrees
  EXPECT_LT(ScoreNaive(a->shifted[0], a->shifted[0], w), -200);
  EXPECT_GT(ScoreNaive(a->shifted[0], b->shifted[0], w), ScoreNaive(a->shifted[0], a->shifted[0], w));
}

TEST(PlaceScore, WeightsFileRoundTripsAndRejectsForeignFiles) {
  const std::string dir = ::testing::TempDir();
  HaarWeights w = HaarWeights::Table1();
  w.w[1][3] = 0.123456789;
  ASSERT_TRUE(SaveWeights(dir + "/w.txt", w).ok());
  const auto back = LoadWeights(dir + "/w.txt");
  ASSERT_TRUE(back.ok()) << back.status().message();
  // Exactly: written with 17 digits (9 before; nav/fuzz/place_files_fuzz.cc
  // asks for the same weights back), so trained weights reload bit for bit.
  EXPECT_EQ(*back, w);
  ASSERT_TRUE(WriteFileAtomically(dir + "/bad.txt", std::string("hello 1\n1 2 3\n")).ok());
  EXPECT_EQ(LoadWeights(dir + "/bad.txt").status().code(), StatusCode::kDataLoss);
  ASSERT_TRUE(WriteFileAtomically(dir + "/short.txt", std::string("omnimerge-haar-weights 1\n1 2 3\n")).ok());
  EXPECT_EQ(LoadWeights(dir + "/short.txt").status().code(), StatusCode::kDataLoss);
}

TEST(PlaceScore, Top60VariantRanksTheSameImageFirst) {
  const HaarWeights w = HaarWeights::Table1();
  std::vector<Top60Signature> sigs;
  for (int i : {0, 50, 100, 460}) {
    const auto p = PreparePanorama(LoadLip6(i));
    ASSERT_TRUE(p.ok());
    sigs.push_back(ComputeTop60Signature(*p));
  }
  for (size_t i = 0; i < sigs.size(); ++i) {
    for (size_t j = 0; j < sigs.size(); ++j) {
      if (i != j) {
        EXPECT_LT(ScoreTop60(sigs[i], sigs[i], w), ScoreTop60(sigs[i], sigs[j], w));
      }
    }
  }
}

TEST(PlaceRotation, BestShiftRecoversTheColumnShiftOfALip6Panorama) {
  // 720-px-wide panoramas: 36 shifts of 20 px each; the query is the target
  // rolled right by 20 k px, so the best shift must be k and the target must
  // beat panoramas of other places.
  SignatureDatabase db;
  const int sources[] = {0, 60, 110};
  for (int s : sources) {
    const auto sig = ComputeShiftedSignatures(Lip6Panorama(s), 1);
    ASSERT_TRUE(sig.ok());
    db.Add(sig->shifted[0], s);
  }
  const cv::Mat target = Lip6Panorama(60);
  const HaarWeights w = HaarWeights::Table1();
  for (int k = 0; k < kNumShifts; ++k) {
    const auto q = ComputeShiftedSignatures(RollRight(target, 20 * k));
    ASSERT_TRUE(q.ok());
    const auto m = db.Query(*q, w);
    EXPECT_EQ(m[1].shift, k);
    EXPECT_LT(m[1].score, m[0].score);
    EXPECT_LT(m[1].score, m[2].score);
    EXPECT_LT(m[1].score, -200) << "k " << k;
  }
  EXPECT_NEAR(RelativeHeadingRad(9), -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(RelativeHeadingRad(27), std::numbers::pi / 2, 1e-12);
  EXPECT_EQ(ShiftColumns(9), 128);
}

}  // namespace
}  // namespace omnimerge::nav
