// omnimerge bench place --images N --json: one query (36 shifted signatures)
// against N database images, with the kernels of nav/place/haar_score.h, and a
// naive-scorer baseline measured in the same run (on a subset, per image).
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "app/command.h"
#include "app/output.h"
#include "nav/place/signature_database.h"
#include <opencv2/imgcodecs.hpp>

namespace omnimerge::app {
namespace {

struct Args {
  int images = 150000;
  int repeats = 7;
  int naive_images = 1000;
  uint64_t seed = 1;
  bool json = false;
};

template <class F>
double MedianMs(int repeats, F&& f) {
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

Status Run(const Args& a) {
  if (a.images < 1 || a.repeats < 1 || a.naive_images < 1) {
    return InvalidArgument("--images, --repeats and --naive-images must be positive");
  }
  std::mt19937_64 rng(a.seed);
  nav::SignatureDatabase db;
  for (int i = 0; i < a.images; ++i) db.Add(nav::RandomSignature(rng), i);
  nav::ShiftedSignatures q;
  for (int s = 0; s < nav::kNumShifts; ++s) q.shifted.push_back(nav::RandomSignature(rng));
  for (auto& s : q.shifted) s.dc = q.shifted[0].dc;
  const nav::HaarWeights w = nav::HaarWeights::Table1();
  volatile float sink = 0;
  auto query = [&](nav::ScorerKind k, size_t count) {
    return MedianMs(a.repeats, [&] { sink = sink + db.Query(q, w, k, 0, count)[0].score; });
  };
  const size_t seeds_db = std::min<size_t>(57, db.size());  // 57 images x 36 shifts = 2,052 signatures
  const size_t naive_n = std::min<size_t>(a.naive_images, db.size());
  const nav::ScorerKind best = nav::ResolveScorer(nav::ScorerKind::kAuto);
  const double ms_best = query(best, db.size());
  const double ms_popcount = query(nav::ScorerKind::kPopcount, db.size());
  const double ms_2052 = MedianMs(std::max(a.repeats, 101), [&] {
    sink = sink + db.Query(q, w, best, 0, seeds_db)[0].score;
  });
  const double ms_naive_subset = MedianMs(std::min(a.repeats, 3), [&] {
    sink = sink + db.Query(q, w, nav::ScorerKind::kNaive, 0, naive_n)[0].score;
  });
  const double naive_ms_per_image = ms_naive_subset / naive_n;
  const double best_ms_per_image = ms_best / db.size();

  // Query signature computation (36 shifts) of a real frame, when the data is there.
  double signature_ms = -1;
  const cv::Mat img = cv::imread(SharedDataDir() + "/places/lip6_outdoor_mini/images/outdoor_kennedylong_000000.png");
  if (!img.empty()) {
    signature_ms = MedianMs(a.repeats, [&] { sink = sink + nav::ComputeShiftedSignatures(img)->shifted[0].dc[0]; });
  }
  const nlohmann::json j = {
      {"benchmark", "place"},
      {"images", a.images},
      {"shifts", nav::kNumShifts},
      {"scorer", nav::ScorerName(best)},
      {"query_ms", ms_best},
      {"query_ms_popcount_scalar", ms_popcount},
      {"query_ms_2052_signatures", ms_2052},
      {"naive_ms_per_image", naive_ms_per_image},
      {"naive_images_measured", naive_n},
      {"naive_query_ms_extrapolated", naive_ms_per_image * a.images},
      {"speedup_vs_naive", naive_ms_per_image / best_ms_per_image},
      {"speedup_scalar_popcount_vs_naive", naive_ms_per_image / (ms_popcount / db.size())},
      {"memory_bytes_per_image", nav::SignatureDatabase::kBytesPerImage},
      {"memory_mb", nav::SignatureDatabase::kBytesPerImage * double(a.images) / 1e6},
      {"signature_ms_36_shifts", signature_ms},
      {"repeats", a.repeats},
  };
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = ctx.Group("bench", kBenchDescription)
                      ->add_subcommand("place", "Haar place query: N images x 36 shifts, vs a naive scorer");
  cmd->add_option("--images", args->images, "database images")->capture_default_str();
  cmd->add_option("--repeats", args->repeats, "timed queries (median)")->capture_default_str();
  cmd->add_option("--naive-images", args->naive_images, "images the naive baseline scores")->capture_default_str();
  cmd->add_option("--seed", args->seed, "signature generator seed")->capture_default_str();
  cmd->add_flag("--json", args->json, "pretty-print the JSON");
  ctx.OnRun(cmd, [args] { return Run(*args); });
}

OMNIMERGE_COMMAND(bench_place, Add);

}  // namespace
}  // namespace omnimerge::app
