// libFuzzer target: the place-recognition text files (nav/place/haar_score.h
// weights, nav/place/place_eval.h loop-closure pairs and frame lists) on
// arbitrary text. Weights that load must validate and save and load back the
// same. Build and run with `make fuzz`.
#include <cstddef>
#include <cstdint>
#include <string>

#include "nav/place/haar_score.h"
#include "nav/place/place_eval.h"
#include "robot/fuzz/fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace nav = omnimerge::nav;
  const omnimerge::fuzz::ScratchFile file({reinterpret_cast<const char*>(data), size});
  if (!file.ok()) return 0;
  if (auto w = nav::LoadWeights(file.path()); w.ok()) {
    if (!w->Validate().ok()) __builtin_trap();
    const std::string again = file.path() + ".weights";
    if (nav::SaveWeights(again, *w).ok()) {
      auto back = nav::LoadWeights(again);
      if (!back.ok() || !(*back == *w)) __builtin_trap();
    }
    std::remove(again.c_str());
  }
  (void)nav::LoadPairsFile(file.path());
  (void)nav::LoadFramesFile(file.path());
  return 0;
}
