#include "worlds/world_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "worlds/internal/geom.h"

namespace omnimerge::worlds {

using internal::Add;
using internal::Cross;
using internal::Dist;
using internal::Dot;
using internal::Mul;
using internal::Norm;
using internal::Sub;

namespace {

constexpr double kTableTop_m = 0.04;   // m, table top thickness
constexpr double kTableLeg_m = 0.05;   // m, square leg side
constexpr double kDoorPanel_m = 0.04;  // m, closed door panel thickness
constexpr double kRegionFloor_m = 0.001;  // m, region floor patches above the floor

Point2 LeftNormal(const Point2& d) {
  const double n = Norm(d);
  return {-d.y / n, d.x / n};
}

void MakeCcw(std::vector<Point2>* poly) {
  if (internal::SignedArea(*poly) < 0) std::reverse(poly->begin(), poly->end());
}

// Left and right offset points of wall joints (mitred, or plain normals at
// open ends). For sharp joints (miter longer than 4 half-thicknesses) each
// segment keeps its own perpendicular ends and a bevel prism fills the gap.
struct Joint {
  Point2 left_in, right_in;    // end of the incoming segment
  Point2 left_out, right_out;  // start of the outgoing segment
  bool bevel = false;
};

std::vector<Joint> WallJoints(const Wall& w, double half) {
  const size_t n = w.points.size();
  std::vector<Joint> joints(n);
  for (size_t j = 0; j < n; ++j) {
    const bool has_in = w.closed || j > 0;
    const bool has_out = w.closed || j + 1 < n;
    const Point2& p = w.points[j];
    Point2 n_in{}, n_out{};
    if (has_in) n_in = LeftNormal(Sub(p, w.points[(j + n - 1) % n]));
    if (has_out) n_out = LeftNormal(Sub(w.points[(j + 1) % n], p));
    if (!has_in) n_in = n_out;
    if (!has_out) n_out = n_in;
    Joint& J = joints[j];
    const Point2 m = Add(n_in, n_out);
    const double mn = Norm(m);
    const double cos_half = mn > 1e-12 ? Dot(Mul(m, 1.0 / mn), n_in) : 0.0;
    if (cos_half > 0.25) {
      const Point2 off = Mul(m, half / (mn * cos_half));
      J.left_in = J.left_out = Add(p, off);
      J.right_in = J.right_out = Sub(p, off);
    } else {
      J.bevel = true;
      J.left_in = Add(p, Mul(n_in, half));
      J.right_in = Sub(p, Mul(n_in, half));
      J.left_out = Add(p, Mul(n_out, half));
      J.right_out = Sub(p, Mul(n_out, half));
    }
  }
  return joints;
}

void AddPrism(std::vector<Point2> fp, double z0, double z1, int32_t mat, SurfaceKind kind,
              int32_t src, std::vector<Prism>* out) {
  if (fp.size() < 3 || !(z1 > z0)) return;
  if (std::abs(internal::SignedArea(fp)) < 1e-10) return;
  MakeCcw(&fp);
  out->push_back({std::move(fp), z0, z1, mat, kind, src});
}

struct Cut {
  double s0, s1;  // m along the segment
  const Door* door;
};

void WallPrisms(const World& world, int wi, const std::vector<std::vector<Cut>>& cuts,
                std::vector<Prism>* out) {
  const Wall& w = world.walls[wi];
  const size_t n = w.points.size();
  if (n < 2) return;
  const double half = 0.5 * world.WallThickness(w);
  const double H = world.WallHeight(w);
  const int32_t mat = std::max(0, world.MaterialIndex(w.material));
  const std::vector<Joint> J = WallJoints(w, half);
  const size_t edges = w.closed ? n : n - 1;
  for (size_t s = 0; s < edges; ++s) {
    const Point2 a = w.points[s];
    const Point2 b = w.points[(s + 1) % n];
    const double len = Dist(a, b);
    if (len < 1e-9) continue;
    const Point2 d = Mul(Sub(b, a), 1.0 / len);
    const Point2 nl = LeftNormal(d);
    auto at = [&](double t) { return Add(a, Mul(d, t)); };
    // Pieces between door cuts, in order.
    std::vector<Cut> segcuts = cuts[s];
    std::sort(segcuts.begin(), segcuts.end(), [](const Cut& x, const Cut& y) { return x.s0 < y.s0; });
    double start = 0;
    bool start_is_joint = true;
    auto piece = [&](double s0, bool j0, double s1, bool j1) {
      const Point2 l0 = j0 ? J[s].left_out : Add(at(s0), Mul(nl, half));
      const Point2 r0 = j0 ? J[s].right_out : Sub(at(s0), Mul(nl, half));
      const Point2 l1 = j1 ? J[(s + 1) % n].left_in : Add(at(s1), Mul(nl, half));
      const Point2 r1 = j1 ? J[(s + 1) % n].right_in : Sub(at(s1), Mul(nl, half));
      AddPrism({r0, r1, l1, l0}, 0, H, mat, SurfaceKind::kWall, wi, out);
    };
    for (const Cut& c : segcuts) {
      if (c.s0 > start + 1e-9) piece(start, start_is_joint, c.s0, false);
      const Point2 p0 = at(c.s0), p1 = at(c.s1);
      const double dh = std::min(c.door->height_m, H);
      AddPrism({Sub(p0, Mul(nl, half)), Sub(p1, Mul(nl, half)), Add(p1, Mul(nl, half)),
                Add(p0, Mul(nl, half))},
               dh, H, mat, SurfaceKind::kLintel, wi, out);
      if (!c.door->open) {
        const double ph = std::min(half, 0.5 * kDoorPanel_m);
        const int32_t dmat = std::max(0, world.MaterialIndex(c.door->material));
        const int32_t di = static_cast<int32_t>(c.door - world.doors.data());
        AddPrism({Sub(p0, Mul(nl, ph)), Sub(p1, Mul(nl, ph)), Add(p1, Mul(nl, ph)),
                  Add(p0, Mul(nl, ph))},
                 0, dh, dmat, SurfaceKind::kDoorPanel, di, out);
      }
      start = c.s1;
      start_is_joint = false;
    }
    if (len > start + 1e-9) piece(start, start_is_joint, len, true);
  }
  // Bevel fills at sharp joints.
  for (size_t j = 0; j < n; ++j) {
    if (!J[j].bevel) continue;
    const Point2& p = w.points[j];
    AddPrism({p, J[j].left_in, J[j].left_out}, 0, H, mat, SurfaceKind::kWall, wi, out);
    AddPrism({p, J[j].right_in, J[j].right_out}, 0, H, mat, SurfaceKind::kWall, wi, out);
  }
}

std::vector<Point2> Rect(const Pose2& X, double cx, double cy, double sx, double sy) {
  std::vector<Point2> r;
  for (const auto& [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    r.push_back(X * Point2{cx + 0.5 * u * sx, cy + 0.5 * v * sy});
  }
  return r;
}

void FurniturePrisms(const World& world, int fi, const MeshOptions& opt, std::vector<Prism>* out) {
  const Furniture& f = world.furniture[fi];
  const int32_t mat = std::max(0, world.MaterialIndex(f.material));
  const Pose2& X = f.X_WF;
  const SurfaceKind K = SurfaceKind::kFurniture;
  if (f.size_m.size() != 3) return;
  const double sx = f.size_m[0], sy = f.size_m[1], sz = f.size_m[2];
  if (f.shape == "box") {
    AddPrism(Rect(X, 0, 0, sx, sy), f.z_m, f.z_m + sz, mat, K, fi, out);
  } else if (f.shape == "cylinder") {
    std::vector<Point2> c;
    const int N = std::max(3, opt.cylinder_sides);
    for (int i = 0; i < N; ++i) {
      const double a = 2 * M_PI * i / N;
      c.push_back(X * Point2{f.radius_m * std::cos(a), f.radius_m * std::sin(a)});
    }
    AddPrism(std::move(c), f.z_m, f.z_m + sz, mat, K, fi, out);
  } else if (f.shape == "table") {
    const double top0 = f.z_m + sz - kTableTop_m;
    AddPrism(Rect(X, 0, 0, sx, sy), top0, f.z_m + sz, mat, K, fi, out);
    const double ox = 0.5 * (sx - kTableLeg_m), oy = 0.5 * (sy - kTableLeg_m);
    for (const auto& [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      AddPrism(Rect(X, u * ox, v * oy, kTableLeg_m, kTableLeg_m), f.z_m, top0, mat, K, fi, out);
    }
  }
}

// Key of a directed footprint edge, to find faces shared by two prisms of
// the same height range (the mitre faces between wall pieces): hidden.
using EdgeKey = std::tuple<int64_t, int64_t, int64_t, int64_t, int64_t, int64_t>;
EdgeKey Key(const Point2& a, const Point2& b, double z0, double z1) {
  auto q = [](double v) { return static_cast<int64_t>(std::llround(v * 1e6)); };
  return {q(a.x), q(a.y), q(b.x), q(b.y), q(z0), q(z1)};
}

// hidden[i][e]: edge e of prism i is shared (reversed) with another prism.
std::vector<std::vector<bool>> HiddenEdges(const std::vector<Prism>& prisms) {
  std::map<EdgeKey, int> count;
  for (const Prism& p : prisms) {
    const size_t n = p.footprint.size();
    for (size_t e = 0; e < n; ++e) ++count[Key(p.footprint[e], p.footprint[(e + 1) % n], p.z0, p.z1)];
  }
  std::vector<std::vector<bool>> hidden(prisms.size());
  for (size_t i = 0; i < prisms.size(); ++i) {
    const Prism& p = prisms[i];
    const size_t n = p.footprint.size();
    hidden[i].resize(n);
    for (size_t e = 0; e < n; ++e) {
      const auto it = count.find(Key(p.footprint[(e + 1) % n], p.footprint[e], p.z0, p.z1));
      hidden[i][e] = it != count.end() && it->second > 0;
    }
  }
  return hidden;
}

double Period(const World& w, int32_t mat) {
  return (mat >= 0 && mat < static_cast<int>(w.materials.size()) && w.materials[mat].period_m > 0)
             ? w.materials[mat].period_m
             : 1.0;
}

void PushTri(TriangleMesh* m, uint32_t a, uint32_t b, uint32_t c, int32_t mat, SurfaceKind k,
             int32_t src) {
  m->triangles.push_back({a, b, c});
  m->triangle_material.push_back(mat);
  m->triangle_kind.push_back(k);
  m->triangle_source.push_back(src);
}

uint32_t PushVertex(TriangleMesh* m, double x, double y, double z, std::array<float, 3> n,
                    double u, double v) {
  m->positions.push_back({float(x), float(y), float(z)});
  m->normals.push_back(n);
  m->uvs.push_back({float(u), float(v)});
  return static_cast<uint32_t>(m->positions.size() - 1);
}

// Horizontal polygon at height z facing up (+z) or down (-z).
void AddCap(TriangleMesh* m, const std::vector<Point2>& poly, double z, bool up, double period,
            int32_t mat, SurfaceKind k, int32_t src) {
  const auto tris = TriangulatePolygon(poly);
  if (tris.empty()) return;
  const uint32_t base = static_cast<uint32_t>(m->positions.size());
  for (const Point2& p : poly) {
    PushVertex(m, p.x, p.y, z, {0, 0, up ? 1.f : -1.f}, p.x / period, p.y / period);
  }
  for (const auto& t : tris) {
    if (up) PushTri(m, base + t[0], base + t[1], base + t[2], mat, k, src);
    else PushTri(m, base + t[0], base + t[2], base + t[1], mat, k, src);
  }
}

void AddPrismMesh(TriangleMesh* m, const Prism& p, const std::vector<bool>& hidden, double period) {
  const size_t n = p.footprint.size();
  double along = 0;
  for (size_t e = 0; e < n; ++e) {
    const Point2& a = p.footprint[e];
    const Point2& b = p.footprint[(e + 1) % n];
    const double len = Dist(a, b);
    if (!hidden[e] && len > 1e-12) {
      const std::array<float, 3> nn = {float((b.y - a.y) / len), float(-(b.x - a.x) / len), 0.f};
      const double u0 = along / period, u1 = (along + len) / period;
      const uint32_t i0 = PushVertex(m, a.x, a.y, p.z0, nn, u0, p.z0 / period);
      const uint32_t i1 = PushVertex(m, b.x, b.y, p.z0, nn, u1, p.z0 / period);
      const uint32_t i2 = PushVertex(m, b.x, b.y, p.z1, nn, u1, p.z1 / period);
      const uint32_t i3 = PushVertex(m, a.x, a.y, p.z1, nn, u0, p.z1 / period);
      PushTri(m, i0, i1, i2, p.material, p.kind, p.source);
      PushTri(m, i0, i2, i3, p.material, p.kind, p.source);
    }
    along += len;
  }
  AddCap(m, p.footprint, p.z1, true, period, p.material, p.kind, p.source);
  if (p.z0 > 1e-9) AddCap(m, p.footprint, p.z0, false, period, p.material, p.kind, p.source);
}

// Imported mesh of furniture fi, posed into W.
TriangleMesh PosedMesh(const World& world, int fi) {
  const Furniture& f = world.furniture[fi];
  TriangleMesh out;
  if (!f.mesh_data) return out;
  const TriangleMesh& src = *f.mesh_data;
  const double c = std::cos(f.X_WF.theta), s = std::sin(f.X_WF.theta);
  out.positions.reserve(src.positions.size());
  for (size_t i = 0; i < src.positions.size(); ++i) {
    const auto& p = src.positions[i];
    out.positions.push_back({float(f.X_WF.x + c * p[0] - s * p[1]),
                             float(f.X_WF.y + s * p[0] + c * p[1]), float(f.z_m + p[2])});
    const auto& nn = i < src.normals.size() ? src.normals[i] : std::array<float, 3>{0, 0, 1};
    out.normals.push_back({float(c * nn[0] - s * nn[1]), float(s * nn[0] + c * nn[1]), nn[2]});
    out.uvs.push_back(i < src.uvs.size() ? src.uvs[i] : std::array<float, 2>{0, 0});
  }
  const int32_t mat = std::max(0, world.MaterialIndex(f.material));
  for (const auto& t : src.triangles) PushTri(&out, t[0], t[1], t[2], mat, SurfaceKind::kFurniture, fi);
  return out;
}

}  // namespace

void TriangleMesh::Append(const TriangleMesh& o) {
  const uint32_t base = static_cast<uint32_t>(positions.size());
  positions.insert(positions.end(), o.positions.begin(), o.positions.end());
  normals.insert(normals.end(), o.normals.begin(), o.normals.end());
  uvs.insert(uvs.end(), o.uvs.begin(), o.uvs.end());
  for (const auto& t : o.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  triangle_material.insert(triangle_material.end(), o.triangle_material.begin(), o.triangle_material.end());
  triangle_kind.insert(triangle_kind.end(), o.triangle_kind.begin(), o.triangle_kind.end());
  triangle_source.insert(triangle_source.end(), o.triangle_source.begin(), o.triangle_source.end());
}

bool TriangleMesh::IsConsistent() const {
  const size_t nv = positions.size(), nt = triangles.size();
  if (normals.size() != nv || uvs.size() != nv) return false;
  if (triangle_material.size() != nt || triangle_kind.size() != nt || triangle_source.size() != nt) {
    return false;
  }
  for (const auto& t : triangles) {
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) return false;
  }
  return true;
}

std::vector<Prism> WorldPrisms(const World& world, const MeshOptions& options) {
  std::vector<Prism> out;
  // Door cuts per wall segment.
  std::vector<std::vector<std::vector<Cut>>> cuts(world.walls.size());
  for (size_t wi = 0; wi < world.walls.size(); ++wi) cuts[wi].resize(world.walls[wi].points.size());
  for (const Door& d : world.doors) {
    const DoorPlacement p = PlaceDoor(world, d);
    if (!p.found) continue;
    cuts[p.wall][p.segment].push_back({p.along_m - 0.5 * d.width_m, p.along_m + 0.5 * d.width_m, &d});
  }
  for (size_t wi = 0; wi < world.walls.size(); ++wi) {
    WallPrisms(world, static_cast<int>(wi), cuts[wi], &out);
  }
  for (size_t fi = 0; fi < world.furniture.size(); ++fi) {
    FurniturePrisms(world, static_cast<int>(fi), options, &out);
  }
  return out;
}

TriangleMesh BuildWorldMesh(const World& world, const MeshOptions& options) {
  TriangleMesh m;
  const std::vector<Prism> prisms = WorldPrisms(world, options);
  const auto hidden = HiddenEdges(prisms);
  for (size_t i = 0; i < prisms.size(); ++i) {
    AddPrismMesh(&m, prisms[i], hidden[i], Period(world, prisms[i].material));
  }
  for (size_t fi = 0; fi < world.furniture.size(); ++fi) {
    if (world.furniture[fi].shape == "mesh") m.Append(PosedMesh(world, static_cast<int>(fi)));
  }
  const Bounds2 b = WorldBounds(world);
  if (!b.empty) {
    const double g = options.floor_margin_m;
    const std::vector<Point2> quad = {{b.min.x - g, b.min.y - g}, {b.max.x + g, b.min.y - g},
                                      {b.max.x + g, b.max.y + g}, {b.min.x - g, b.max.y + g}};
    if (options.floor) {
      const int32_t fm = std::max(0, world.MaterialIndex(world.floor_material));
      AddCap(&m, quad, 0.0, true, Period(world, fm), fm, SurfaceKind::kFloor, -1);
    }
    if (options.ceiling && !world.ceiling_material.empty()) {
      const int32_t cm = world.MaterialIndex(world.ceiling_material);
      if (cm >= 0) {
        AddCap(&m, quad, world.wall_height_m, false, Period(world, cm), cm, SurfaceKind::kCeiling, -1);
      }
    }
  }
  if (options.region_floors) {
    for (size_t ri = 0; ri < world.regions.size(); ++ri) {
      const Region& r = world.regions[ri];
      if (r.floor_material.empty()) continue;
      const int32_t rm = world.MaterialIndex(r.floor_material);
      if (rm < 0) continue;
      std::vector<Point2> poly = r.polygon;
      MakeCcw(&poly);
      AddCap(&m, poly, kRegionFloor_m, true, Period(world, rm), rm, SurfaceKind::kFloor,
             static_cast<int32_t>(ri));
    }
  }
  return m;
}

double DistanceToSegment(const Segment2& s, const Point2& p) {
  return internal::PointSegmentDistance(p, s.a, s.b);
}

std::vector<Segment2> SliceAtHeight(const World& world, double z_m, const MeshOptions& options) {
  std::vector<Segment2> out;
  const std::vector<Prism> prisms = WorldPrisms(world, options);
  const auto hidden = HiddenEdges(prisms);
  for (size_t i = 0; i < prisms.size(); ++i) {
    const Prism& p = prisms[i];
    if (!(p.z0 <= z_m && z_m < p.z1)) continue;
    const size_t n = p.footprint.size();
    for (size_t e = 0; e < n; ++e) {
      if (!hidden[i][e]) out.push_back({p.footprint[e], p.footprint[(e + 1) % n], p.material});
    }
  }
  for (size_t fi = 0; fi < world.furniture.size(); ++fi) {
    if (world.furniture[fi].shape != "mesh") continue;
    const std::vector<Segment2> s = SliceMesh(PosedMesh(world, static_cast<int>(fi)), z_m);
    out.insert(out.end(), s.begin(), s.end());
  }
  return out;
}

std::vector<Segment2> SliceMesh(const TriangleMesh& mesh, double z) {
  std::vector<Segment2> out;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    double P[3][3];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) P[k][c] = mesh.positions[tri[k]][c];
    }
    const double d[3] = {P[0][2] - z, P[1][2] - z, P[2][2] - z};
    Point2 hits[2];
    int nh = 0;
    for (int k = 0; k < 3 && nh < 2; ++k) {
      const int j = (k + 1) % 3;
      const bool ak = d[k] >= 0, aj = d[j] >= 0;
      if (ak == aj) continue;
      const double s = d[k] / (d[k] - d[j]);
      hits[nh++] = {P[k][0] + s * (P[j][0] - P[k][0]), P[k][1] + s * (P[j][1] - P[k][1])};
    }
    if (nh != 2) continue;
    // Outward normal of the face (right-hand rule), projected on the plane.
    const double ux = P[1][0] - P[0][0], uy = P[1][1] - P[0][1], uz = P[1][2] - P[0][2];
    const double vx = P[2][0] - P[0][0], vy = P[2][1] - P[0][1], vz = P[2][2] - P[0][2];
    const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz;
    Point2 a = hits[0], b = hits[1];
    // Direction must be (-ny, nx) so the solid is on the left.
    if ((b.x - a.x) * (-ny) + (b.y - a.y) * nx < 0) std::swap(a, b);
    if (Dist(a, b) < 1e-12) continue;
    const int32_t mat = t < mesh.triangle_material.size() ? mesh.triangle_material[t] : 0;
    out.push_back({a, b, mat});
  }
  return out;
}

std::vector<std::array<uint32_t, 3>> TriangulatePolygon(const std::vector<Point2>& polygon) {
  std::vector<std::array<uint32_t, 3>> tris;
  const size_t n = polygon.size();
  if (n < 3) return tris;
  const double area = internal::SignedArea(polygon);
  if (std::abs(area) < 1e-14) return tris;
  std::vector<uint32_t> idx(n);
  for (size_t i = 0; i < n; ++i) idx[i] = static_cast<uint32_t>(area > 0 ? i : n - 1 - i);
  auto convex = [&](const Point2& a, const Point2& b, const Point2& c) {
    return Cross(Sub(b, a), Sub(c, b)) > 1e-14;
  };
  auto inside = [&](const Point2& p, const Point2& a, const Point2& b, const Point2& c) {
    return Cross(Sub(b, a), Sub(p, a)) >= 0 && Cross(Sub(c, b), Sub(p, b)) >= 0 &&
           Cross(Sub(a, c), Sub(p, c)) >= 0;
  };
  size_t guard = 0;
  while (idx.size() > 3 && guard++ < n * n) {
    bool clipped = false;
    for (size_t i = 0; i < idx.size(); ++i) {
      const uint32_t ia = idx[(i + idx.size() - 1) % idx.size()], ib = idx[i],
                     ic = idx[(i + 1) % idx.size()];
      const Point2 &a = polygon[ia], &b = polygon[ib], &c = polygon[ic];
      if (!convex(a, b, c)) continue;
      bool ear = true;
      for (uint32_t k : idx) {
        if (k == ia || k == ib || k == ic) continue;
        if (inside(polygon[k], a, b, c)) {
          ear = false;
          break;
        }
      }
      if (!ear) continue;
      tris.push_back({ia, ib, ic});
      idx.erase(idx.begin() + static_cast<long>(i));
      clipped = true;
      break;
    }
    if (!clipped) {
      // Degenerate (collinear) remainder: drop a vertex with zero turn.
      bool dropped = false;
      for (size_t i = 0; i < idx.size(); ++i) {
        const Point2& a = polygon[idx[(i + idx.size() - 1) % idx.size()]];
        const Point2& b = polygon[idx[i]];
        const Point2& c = polygon[idx[(i + 1) % idx.size()]];
        if (std::abs(Cross(Sub(b, a), Sub(c, b))) <= 1e-14) {
          idx.erase(idx.begin() + static_cast<long>(i));
          dropped = true;
          break;
        }
      }
      if (!dropped) break;
    }
  }
  if (idx.size() == 3 && convex(polygon[idx[0]], polygon[idx[1]], polygon[idx[2]])) {
    tris.push_back({idx[0], idx[1], idx[2]});
  }
  return tris;
}

}  // namespace omnimerge::worlds
