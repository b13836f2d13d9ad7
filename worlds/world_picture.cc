#include "worlds/world_picture.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace {

cv::Scalar Bgr(const Color& c, double scale = 1.0) {
  return cv::Scalar(std::clamp(c.b * scale, 0.0, 1.0) * 255, std::clamp(c.g * scale, 0.0, 1.0) * 255,
                    std::clamp(c.r * scale, 0.0, 1.0) * 255);
}

struct Canvas {
  cv::Mat img;
  double s = 40;
  Bounds2 b;
  int margin = 24;
  cv::Point P(const Point2& p) const {
    return {static_cast<int>(std::lround((p.x - b.min.x) * s)) + margin,
            static_cast<int>(std::lround((b.max.y - p.y) * s)) + margin};
  }
  std::vector<cv::Point> Poly(const std::vector<Point2>& pts) const {
    std::vector<cv::Point> out;
    for (const Point2& p : pts) out.push_back(P(p));
    return out;
  }
  void Fill(const std::vector<Point2>& pts, const cv::Scalar& c) {
    const std::vector<std::vector<cv::Point>> polys = {Poly(pts)};
    cv::fillPoly(img, polys, c, cv::LINE_AA);
  }
  void Outline(const std::vector<Point2>& pts, const cv::Scalar& c, int t = 1) {
    const std::vector<std::vector<cv::Point>> polys = {Poly(pts)};
    cv::polylines(img, polys, true, c, t, cv::LINE_AA);
  }
  void Label(const std::string& text, const Point2& at, const cv::Scalar& c, double size = 0.45) {
    int base = 0;
    const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, size, 1, &base);
    const cv::Point p = P(at) - cv::Point(ts.width / 2, -ts.height / 2);
    cv::putText(img, text, p, cv::FONT_HERSHEY_SIMPLEX, size, cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
    cv::putText(img, text, p, cv::FONT_HERSHEY_SIMPLEX, size, c, 1, cv::LINE_AA);
  }
};

Color MaterialColor(const World& w, int32_t m) {
  return (m >= 0 && m < static_cast<int>(w.materials.size())) ? w.materials[m].Rgb() : Color{};
}

Point2 Centroid(const std::vector<Point2>& poly) {
  Point2 c{0, 0};
  for (const Point2& p : poly) c = {c.x + p.x, c.y + p.y};
  return {c.x / poly.size(), c.y / poly.size()};
}

void DrawRegions(const World& world, Canvas* cv) {
  static const Color kTints[] = {{0.85, 0.92, 1.0}, {0.9, 1.0, 0.88}, {1.0, 0.93, 0.85},
                                 {0.95, 0.88, 1.0}, {1.0, 1.0, 0.85}, {0.88, 1.0, 0.98}};
  for (size_t i = 0; i < world.regions.size(); ++i) {
    cv->Fill(world.regions[i].polygon, Bgr(kTints[i % 6]));
  }
}

void DrawGrid(Canvas* cv) {
  const cv::Scalar grid(225, 225, 225);
  for (double x = std::ceil(cv->b.min.x); x <= cv->b.max.x; x += 1) {
    cv::line(cv->img, cv->P({x, cv->b.min.y}), cv->P({x, cv->b.max.y}), grid, 1);
  }
  for (double y = std::ceil(cv->b.min.y); y <= cv->b.max.y; y += 1) {
    cv::line(cv->img, cv->P({cv->b.min.x, y}), cv->P({cv->b.max.x, y}), grid, 1);
  }
}

void DrawSolids(const World& world, Canvas* cv) {
  const std::vector<Prism> prisms = WorldPrisms(world);
  // Lowest first, so table tops outline over their legs; lintels skipped.
  for (const Prism& p : prisms) {
    const Color c = MaterialColor(world, p.material);
    switch (p.kind) {
      case SurfaceKind::kWall:
        cv->Fill(p.footprint, Bgr(c, 0.6));
        break;
      case SurfaceKind::kDoorPanel:
        cv->Fill(p.footprint, cv::Scalar(30, 30, 220));
        cv->Outline(p.footprint, cv::Scalar(0, 0, 150), 2);
        break;
      case SurfaceKind::kFurniture:
        if (p.z0 > 0.3) {
          cv->Outline(p.footprint, Bgr(c, 0.5), 1);  // table top: the laser passes under
        } else {
          cv->Fill(p.footprint, Bgr(c, 0.9));
          cv->Outline(p.footprint, cv::Scalar(40, 40, 40), 1);
        }
        break;
      default:
        break;
    }
  }
  for (const Furniture& f : world.furniture) {
    if (f.shape != "mesh" || !f.mesh_data) continue;
    World one;
    one.materials = world.materials;
    one.furniture = {f};
    MeshOptions mo;
    mo.floor = false;
    mo.ceiling = false;
    const TriangleMesh m = BuildWorldMesh(one, mo);
    for (const auto& t : m.triangles) {
      std::vector<Point2> tri;
      for (int k = 0; k < 3; ++k) tri.push_back({m.positions[t[k]][0], m.positions[t[k]][1]});
      cv->Fill(tri, Bgr(MaterialColor(world, world.MaterialIndex(f.material)), 0.8));
    }
  }
  // Open doors: a green line across the opening.
  for (const Door& d : world.doors) {
    if (!d.open) continue;
    const DoorPlacement p = PlaceDoor(world, d);
    if (!p.found) continue;
    const Wall& w = world.walls[p.wall];
    const Point2 a = w.points[p.segment], b = w.points[(p.segment + 1) % w.points.size()];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const Point2 u{(b.x - a.x) / len, (b.y - a.y) / len};
    const Point2 c0{d.center.x - 0.5 * d.width_m * u.x, d.center.y - 0.5 * d.width_m * u.y};
    const Point2 c1{d.center.x + 0.5 * d.width_m * u.x, d.center.y + 0.5 * d.width_m * u.y};
    cv::line(cv->img, cv->P(c0), cv->P(c1), cv::Scalar(40, 170, 40), 2, cv::LINE_AA);
  }
}

void DrawPoses(const World& world, const PictureOptions& o, Canvas* cv) {
  for (const NamedPose& np : world.start_poses) {
    const Pose2& X = np.X_WB;
    const cv::Scalar col(200, 90, 20);
    cv::circle(cv->img, cv->P({X.x, X.y}), std::max(3, static_cast<int>(0.25 * cv->s)), col, 2, cv::LINE_AA);
    const Point2 tip = X * Point2{0.4, 0};
    cv::arrowedLine(cv->img, cv->P({X.x, X.y}), cv->P(tip), col, 2, cv::LINE_AA, 0, 0.3);
    if (o.labels) cv->Label(np.name, {X.x, X.y - 0.45}, col, 0.4);
  }
}

}  // namespace

Status PictureOptions::Validate() const {
  if (!(px_per_m > 0) || !std::isfinite(px_per_m)) return InvalidArgument("px_per_m must be > 0");
  if (margin_px < 0) return InvalidArgument("margin_px must be >= 0");
  if (max_side_px < 64) return InvalidArgument("max_side_px must be >= 64");
  return Status::Ok();
}

Result<std::vector<uint8_t>> RenderWorldPicture(const World& world, const PictureOptions& o) {
  OM_RETURN_IF_ERROR(o.Validate());
  Canvas cv;
  cv.b = WorldBounds(world);
  if (cv.b.empty) return InvalidArgument("world '" + world.name + "' is empty: nothing to draw");
  cv.margin = o.margin_px;
  const double w_m = std::max(cv.b.max.x - cv.b.min.x, 0.1), h_m = std::max(cv.b.max.y - cv.b.min.y, 0.1);
  cv.s = std::min(o.px_per_m, (o.max_side_px - 2.0 * o.margin_px) / std::max(w_m, h_m));
  cv.s = std::max(cv.s, 1.0);
  const int W = static_cast<int>(std::ceil(w_m * cv.s)) + 2 * o.margin_px;
  const int H = static_cast<int>(std::ceil(h_m * cv.s)) + 2 * o.margin_px + 16;
  cv.img = cv::Mat(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  DrawRegions(world, &cv);
  DrawGrid(&cv);
  DrawSolids(world, &cv);
  DrawPoses(world, o, &cv);
  if (o.labels) {
    for (const Region& r : world.regions) cv.Label(r.name, Centroid(r.polygon), cv::Scalar(90, 40, 40), 0.5);
  }
  // Scale bar: 1 m.
  const cv::Point s0(o.margin_px, H - 10), s1(o.margin_px + static_cast<int>(cv.s), H - 10);
  cv::line(cv.img, s0, s1, cv::Scalar(0, 0, 0), 2);
  cv::putText(cv.img, "1 m", s1 + cv::Point(6, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", cv.img, png)) return Internal("PNG encoding failed");
  return png;
}

}  // namespace omnimerge::worlds
