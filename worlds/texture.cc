#include "worlds/texture.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

namespace omnimerge::worlds {
namespace {

// Deterministic uniform in [0, 1) from raw generator bits.
double Uniform(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// Tileable value noise: a G x G lattice wrapping around, smooth interpolation.
class TileNoise {
 public:
  TileNoise(uint64_t seed, int octaves) {
    std::mt19937_64 g(seed);
    for (int o = 0; o < octaves; ++o) {
      const int G = 4 << o;
      std::vector<double> lattice(static_cast<size_t>(G) * G);
      for (double& v : lattice) v = Uniform(g);
      lattices_.push_back(std::move(lattice));
    }
  }
  // u, v in [0, 1) (one period); result in [0, 1].
  double operator()(double u, double v) const {
    double sum = 0, amp = 1, norm = 0;
    for (size_t o = 0; o < lattices_.size(); ++o) {
      const int G = 4 << o;
      const double x = u * G, y = v * G;
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      const double fx = Smooth(x - x0), fy = Smooth(y - y0);
      auto L = [&](int i, int j) {
        return lattices_[o][static_cast<size_t>(((j % G) + G) % G) * G + ((i % G) + G) % G];
      };
      const double a = L(x0, y0) + fx * (L(x0 + 1, y0) - L(x0, y0));
      const double b = L(x0, y0 + 1) + fx * (L(x0 + 1, y0 + 1) - L(x0, y0 + 1));
      sum += amp * (a + fy * (b - a));
      norm += amp;
      amp *= 0.5;
    }
    return sum / norm;
  }

 private:
  static double Smooth(double t) { return t * t * (3 - 2 * t); }
  std::vector<std::vector<double>> lattices_;
};

uint8_t Byte(double v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

Color Mix(const Color& a, const Color& b, double t) {
  return {a.r + t * (b.r - a.r), a.g + t * (b.g - a.g), a.b + t * (b.b - a.b)};
}
Color Scale(const Color& a, double s) { return {a.r * s, a.g * s, a.b * s}; }

template <typename F>
TextureImage Fill(int n, F&& f) {
  TextureImage img;
  img.width = img.height = n;
  img.rgb.resize(static_cast<size_t>(n) * n * 3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      // Row 0 is v close to 0 (the bottom): OpenGL's glTexImage2D order.
      const double u = (x + 0.5) / n, v = (y + 0.5) / n;
      const Color c = f(u, v);
      uint8_t* p = &img.rgb[(static_cast<size_t>(y) * n + x) * 3];
      p[0] = Byte(c.r);
      p[1] = Byte(c.g);
      p[2] = Byte(c.b);
    }
  }
  return img;
}

}  // namespace

Color TextureImage::At(int x, int y) const {
  const uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
  return {p[0] / 255.0, p[1] / 255.0, p[2] / 255.0};
}

Result<TextureImage> MakeTexture(const Material& m, int n, const std::string& base_dir) {
  if (n < 4) return InvalidArgument("texture size must be at least 4 px");
  const Color c1 = m.Rgb(), c2 = m.Rgb2();
  const std::string& p = m.pattern;
  if (p == "plain") return Fill(4, [&](double, double) { return c1; });
  if (p == "checker") {
    return Fill(n, [&](double u, double v) { return ((u < 0.5) != (v < 0.5)) ? c2 : c1; });
  }
  if (p == "stripes") {
    const bool vertical = (m.seed & 1) != 0;
    return Fill(n, [&](double u, double v) {
      const double t = vertical ? u : v;
      return (static_cast<int>(t * 8) % 2 == 0) ? c1 : c2;
    });
  }
  if (p == "noise") {
    const TileNoise noise(m.seed, 4);
    return Fill(n, [&](double u, double v) { return Mix(c1, c2, noise(u, v)); });
  }
  if (p == "wood") {
    const TileNoise noise(m.seed, 3);
    return Fill(n, [&](double u, double v) {
      // 6 rings per period along v, wobbling with the noise; periodic in u and v.
      const double ring = 6.0 * v + 1.5 * noise(u, v) + 0.3 * std::sin(2 * M_PI * u);
      const double t = 0.5 + 0.5 * std::sin(2 * M_PI * ring);
      return Mix(c1, c2, t * t);
    });
  }
  if (p == "bricks") {
    std::mt19937_64 g(m.seed);
    double jitter[4][2];
    for (auto& row : jitter) {
      for (double& j : row) j = 0.85 + 0.3 * Uniform(g);
    }
    return Fill(n, [&](double u, double v) {
      const int row = std::min(3, static_cast<int>(v * 4));
      const double fv = v * 4 - row;
      double bu = u * 2 + (row % 2 ? 0.5 : 0.0);
      const int col = static_cast<int>(std::floor(bu)) % 2;
      const double fu = bu - std::floor(bu);
      const double mortar = 0.06;
      if (fv < mortar || fu < mortar * 0.5) return c2;
      return Scale(c1, jitter[row][col]);
    });
  }
  if (p == "image") {
    std::filesystem::path path(m.image);
    if (path.is_relative() && !base_dir.empty()) path = std::filesystem::path(base_dir) / path;
    const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) return DataLoss("texture image '" + path.string() + "' is missing or unreadable");
    cv::Mat rgb, flipped;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    cv::flip(rgb, flipped, 0);  // the picture's top row at v = 1
    rgb = flipped;
    TextureImage img;
    img.width = rgb.cols;
    img.height = rgb.rows;
    img.rgb.resize(static_cast<size_t>(rgb.cols) * rgb.rows * 3);
    for (int y = 0; y < rgb.rows; ++y) {
      std::copy_n(rgb.ptr<uint8_t>(y), rgb.cols * 3, &img.rgb[static_cast<size_t>(y) * rgb.cols * 3]);
    }
    return img;
  }
  return InvalidArgument("material '" + m.name + "': unknown pattern '" + p + "'");
}

Result<TextureImage> MakeWorldTexture(const World& world, int index, int size_px) {
  if (index < 0 || index >= static_cast<int>(world.materials.size())) {
    return OutOfRange("material index " + std::to_string(index) + " out of range");
  }
  const std::string dir =
      world.source_path.empty() ? "" : std::filesystem::path(world.source_path).parent_path().string();
  return MakeTexture(world.materials[index], size_px, dir);
}

}  // namespace omnimerge::worlds
