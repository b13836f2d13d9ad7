// Accuracy on the Lip6 Outdoor mini set (300 real frames, 145 loop queries)
// and weight training (nav/place/place_eval.h, weight_training.h).
#include <gtest/gtest.h>

#include <random>

#include "nav/place/place_eval.h"
#include "nav/place/weight_training.h"
#include "tests/place_test_util.h"

namespace omnimerge::nav {
namespace {

PlaceEvalOptions Lip6Options() {
  PlaceEvalOptions o;
  const std::string d = place_test::Lip6Dir();
  o.images_dir = d + "/images";
  o.ground_truth_path = d + "/groundtruth_pairs.txt";
  o.frames_path = d + "/frames.txt";
  o.num_shifts = 1;  // perspective frames: no column-shift rotation
  return o;
}

TEST(PlaceEval, Lip6BestMatchesBeatChanceAndFrameworksAreConsistent) {
  const auto r = RunPlaceEval(Lip6Options());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->images, 300);
  EXPECT_EQ(r->queries_with_loop, 145);  // frames 460-604 revisit 0-146
  // Under random ranking the number of queries whose best candidate is a true
  // loop is binomial-like with the mean and sd computed by the eval; the
  // signature must beat it by far (10 sd), whatever the exact figure.
  EXPECT_GT(r->top1_hits, r->top1_chance_mean + 10 * r->top1_chance_sd)
      << "hits " << r->top1_hits << " chance " << r->top1_chance_mean << " +- " << r->top1_chance_sd;
  // True pairs score lower (better) than others on average.
  EXPECT_LT(r->mean_score_true, r->mean_score_false);
  for (const FrameworkResult* f : {&r->rank, &r->probabilistic}) {
    EXPECT_EQ(f->true_positives + f->type_i + f->type_ii + f->true_negatives, 300);
    EXPECT_LE(f->true_positives + f->type_ii, 145 + f->type_i);
    EXPECT_GE(f->recall_at_100_precision, 0.0);
    EXPECT_LE(f->recall_at_100_precision, 1.0);
    ASSERT_FALSE(f->pr.empty());
  }
  // With every best candidate accepted, the rank framework's recall is the
  // share of loop queries whose best candidate is right.
  EXPECT_NEAR(r->rank.pr.back().recall, static_cast<double>(r->top1_hits) / 145, 1e-12);
}

TEST(PlaceEval, BadInputsAreClearErrors) {
  PlaceEvalOptions o = Lip6Options();
  o.frames_path = o.ground_truth_path;  // 2 integers per line
  EXPECT_FALSE(RunPlaceEval(o).ok());
  o = Lip6Options();
  o.images_dir = "/nonexistent";
  EXPECT_EQ(RunPlaceEval(o).status().code(), StatusCode::kNotFound);
}

TEST(PlaceTrain, LogisticRegressionLearnsWhatMatchingPairsShare) {
  // Matching pairs: the target is the query with 25 % of its signs flipped and
  // a small DC change; non-matching: independent signatures.
  std::mt19937_64 rng(21);
  std::vector<TrainingPair> pairs;
  std::bernoulli_distribution flip(0.25);
  for (int i = 0; i < 400; ++i) {
    TrainingPair p;
    p.query = place_test::RandomSignature(rng);
    p.match = i % 2 == 0;
    if (p.match) {
      p.target = p.query;
      for (int c = 0; c < kChannels; ++c)
        for (int y = 0; y < kBoxHeight; ++y)
          for (int x = 0; x < kBoxWidth; ++x) {
            const BoxSlot& b = BoxSlotOf(c, x, y);
            if (b.lane >= 0 && flip(rng)) p.target.bits[b.lane / 2] ^= uint64_t{1} << (32 * (b.lane % 2) + b.bit);
          }
      for (int c = 0; c < 3; ++c) p.target.dc[c] = p.query.dc[c] + 0.01f;
    } else {
      p.target = place_test::RandomSignature(rng);
    }
    pairs.push_back(p);
  }
  const auto r = TrainWeights(pairs);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_GT(r->training_accuracy, 0.99);
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT(r->weights.w[c][0], 0.0) << c;  // larger DC difference: less likely a match
    EXPECT_GT(r->weights.w[c][5], 0.0) << c;  // agreeing signs: more likely
  }
  // The learned score separates the classes (what Eq. (1) is for).
  double worst_match = -1e9, best_non = 1e9;
  for (const TrainingPair& p : pairs) {
    const double s = ScoreNaive(p.query, p.target, r->weights);
    if (p.match) worst_match = std::max(worst_match, s);
    else best_non = std::min(best_non, s);
  }
  EXPECT_LT(worst_match, best_non);
  std::vector<TrainingPair> one_class(pairs.begin(), pairs.begin() + 1);
  EXPECT_FALSE(TrainWeights(one_class).ok());
}

}  // namespace
}  // namespace omnimerge::nav
