// Shared helpers of the place recognition tests (tests/place_*_test.cc).
#pragma once

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

#include "nav/place/haar_signature.h"

namespace omnimerge::place_test {

inline std::string Lip6Dir() { return std::string(OMNIMERGE_SHARED_DIR) + "/data/places/lip6_outdoor_mini"; }

inline std::string Lip6Image(int original_index) {
  char name[64];
  std::snprintf(name, sizeof(name), "/images/outdoor_kennedylong_%06d.png", original_index);
  return Lip6Dir() + name;
}

inline cv::Mat LoadLip6(int original_index) {
  cv::Mat m = cv::imread(Lip6Image(original_index), cv::IMREAD_COLOR);
  EXPECT_FALSE(m.empty()) << Lip6Image(original_index);
  return m;
}

// A panorama-shaped (4:1) colour image: four Lip6 frames side by side, each
// resized to side x side.
inline cv::Mat Lip6Panorama(int first_index, int side = 180) {
  cv::Mat pano(side, 4 * side, CV_8UC3);
  for (int k = 0; k < 4; ++k) {
    cv::Mat tile;
    cv::resize(LoadLip6(first_index + 7 * k), tile, cv::Size(side, side), 0, 0, cv::INTER_AREA);
    tile.copyTo(pano(cv::Rect(k * side, 0, side, side)));
  }
  return pano;
}

// `src` circularly shifted right by `d` columns: out(x) = src(x - d).
inline cv::Mat RollRight(const cv::Mat& src, int d) {
  const int w = src.cols;
  d = ((d % w) + w) % w;
  cv::Mat out(src.size(), src.type());
  if (d == 0) {
    src.copyTo(out);
    return out;
  }
  src(cv::Rect(w - d, 0, d, src.rows)).copyTo(out(cv::Rect(0, 0, d, src.rows)));
  src(cv::Rect(0, 0, w - d, src.rows)).copyTo(out(cv::Rect(d, 0, w - d, src.rows)));
  return out;
}

using nav::RandomSignature;

}  // namespace omnimerge::place_test
