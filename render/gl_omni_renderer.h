// The GL ES 3 half of OmniCamera: scene on the GPU (or llvmpipe), a cube map
// rendered at the viewpoint, and a full-screen pass that samples the cube map
// through the per-pixel direction table. Internal to render/ (OmniCamera is
// the API). Every call needs the owning EglContext current.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "render/lighting.h"
#include "render/scene.h"

namespace omnimerge::render {

class GlOmniRenderer {
 public:
  struct Config {
    int width = 0, height = 0;  // px, raw image
    int cube_px = 256;          // px, cube face
    bool mipmaps = true;
  };
  // table: width * height * 4 floats per raw pixel (row 0 = image row 0):
  // the unit viewing direction in the cube frame Q (base-aligned: x forward,
  // y left, z up) and 1 when the pixel is in the ring, 0 otherwise.
  static Result<std::unique_ptr<GlOmniRenderer>> Create(const Scene& scene,
                                                        const ShadingLights& lights,
                                                        const std::vector<float>& table,
                                                        const Config& config);
  ~GlOmniRenderer();

  // Renders with the cube frame Q at centre_W (m), rotated by yaw_WQ (rad)
  // about z, into rgb (width * height * 3 bytes).
  Status Render(const Vec3f& centre_W, double yaw_WQ, uint8_t* rgb);
  int faces_rendered() const;

 private:
  GlOmniRenderer() = default;
  struct Batch {
    int material = 0;
    int first = 0, count = 0;  // vertices
  };
  Config config_;
  ShadingLights lights_;
  std::vector<Batch> batches_;
  std::vector<Vec3f> material_colors_;
  std::vector<int> material_texture_;   // GL texture index into textures_, -1 = none
  std::array<bool, 6> face_used_{};
  Vec3f background_{0, 0, 0};
  unsigned face_program_ = 0, final_program_ = 0;
  unsigned vao_ = 0, vbo_ = 0, empty_vao_ = 0;
  unsigned cube_tex_ = 0, depth_rb_ = 0, cube_fbo_ = 0;
  unsigned table_tex_ = 0, out_tex_ = 0, out_fbo_ = 0;
  std::vector<unsigned> textures_;
  std::vector<uint8_t> rgba_;
};

}  // namespace omnimerge::render
