// The top-down picture: a decodable PNG of the expected size, with the closed
// high-voltage door drawn red and free floor left light.
#include "worlds/world_picture.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "worlds/world_loader.h"

namespace omnimerge::worlds {
namespace {

TEST(WorldPicture, FloorPlanShowsClosedDoorInRed) {
  Result<World> w = LoadWorld("floor");
  ASSERT_TRUE(w.ok()) << w.status().message();
  PictureOptions o;
  o.px_per_m = 20;
  o.labels = false;
  Result<std::vector<uint8_t>> png = RenderWorldPicture(*w, o);
  ASSERT_TRUE(png.ok()) << png.status().message();
  const cv::Mat img = cv::imdecode(*png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  const Bounds2 b = WorldBounds(*w);
  EXPECT_NEAR(img.cols, (b.max.x - b.min.x) * 20 + 2 * o.margin_px, 2);
  auto px = [&](double x, double y) {
    return img.at<cv::Vec3b>(static_cast<int>(std::lround((b.max.y - y) * 20)) + o.margin_px,
                             static_cast<int>(std::lround((x - b.min.x) * 20)) + o.margin_px);
  };
  const cv::Vec3b door = px(12.0, 0.0);  // high-voltage lab door centre (BGR)
  EXPECT_GE(door[2], 140);  // panel fill or its dark-red outline
  EXPECT_LT(door[1], 80);
  const cv::Vec3b wall = px(9.0, 0.0);   // the hv wall beside it is not red
  EXPECT_LT(wall[2] - wall[1], 100);
  const cv::Vec3b floor = px(2.0, 6.0);  // free floor in G15
  EXPECT_GT(floor[0] + floor[1] + floor[2], 600);
}

TEST(WorldPicture, EmptyWorldIsAnError) {
  World w;
  EXPECT_FALSE(RenderWorldPicture(w).ok());
  PictureOptions o;
  o.px_per_m = 0;
  EXPECT_FALSE(o.Validate().ok());
}

}  // namespace
}  // namespace omnimerge::worlds
