#include "render/gl_omni_renderer.h"

#include <GLES3/gl3.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace omnimerge::render {
namespace {

constexpr float kNear = 0.01f;  // m
constexpr float kFar = 500.0f;  // m

const char* kFaceVs = R"(#version 300 es
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_mvp;
out vec3 v_pos;
out vec3 v_nrm;
out vec2 v_uv;
void main() {
  v_pos = a_pos;
  v_nrm = a_nrm;
  v_uv = a_uv;
  gl_Position = u_mvp * vec4(a_pos, 1.0);
}
)";

// The shading formula of render/scene.h (same as lighting.cc's Shade).
const char* kFaceFs = R"(#version 300 es
precision highp float;
in vec3 v_pos;
in vec3 v_nrm;
in vec2 v_uv;
uniform vec3 u_eye;
uniform vec3 u_color;
uniform int u_textured;
uniform sampler2D u_tex;
uniform vec3 u_ambient;
uniform int u_npoint;
uniform int u_ndir;
uniform vec4 u_lamp_pos[16];
uniform vec3 u_lamp_rad[16];
uniform float u_exposure;
uniform float u_inv_falloff2;
out vec4 o_color;
void main() {
  vec3 n = v_nrm;
  float len = length(n);
  if (len > 0.0) n /= len;
  if (dot(n, u_eye - v_pos) < 0.0) n = -n;
  vec3 L = u_ambient;
  // Point lamps first, then directional ones (uploaded in that order).
  for (int i = 0; i < u_npoint; ++i) {
    vec3 l = u_lamp_pos[i].xyz - v_pos;
    float d2 = dot(l, l);
    L += (max(0.0, dot(n, l)) * inversesqrt(max(d2, 1e-20)) / (1.0 + d2 * u_inv_falloff2)) * u_lamp_rad[i];
  }
  for (int i = u_npoint; i < u_npoint + u_ndir; ++i) {
    L += max(0.0, -dot(n, u_lamp_pos[i].xyz)) * u_lamp_rad[i];
  }
  vec3 albedo = u_color;
  if (u_textured != 0) albedo *= texture(u_tex, v_uv).rgb;
  o_color = vec4(clamp(u_exposure * albedo * L, 0.0, 1.0), 1.0);
}
)";

const char* kFinalVs = R"(#version 300 es
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

const char* kFinalFs = R"(#version 300 es
precision highp float;
uniform highp sampler2D u_table;
uniform highp samplerCube u_cube;
out vec4 o_color;
void main() {
  vec4 d = texelFetch(u_table, ivec2(gl_FragCoord.xy), 0);
  o_color = d.w < 0.5 ? vec4(0.0, 0.0, 0.0, 1.0) : vec4(texture(u_cube, d.xyz).rgb, 1.0);
}
)";

// Rows of the view rotation for cube face f (GL_TEXTURE_CUBE_MAP_POSITIVE_X + f):
// view x = s_c, view y = t_c, view -z = m_a of the OpenGL ES 3.0 cube map
// face selection table (spec section 3.8.10), so a framebuffer pixel (x, y)
// of face f is texel (s, t) = ((x + 0.5) / N, (y + 0.5) / N).
constexpr float kFaceRows[6][9] = {
    {0, 0, -1, 0, -1, 0, -1, 0, 0},  // +X: sc = -rz, tc = -ry, ma = rx
    {0, 0, 1, 0, -1, 0, 1, 0, 0},    // -X: sc = rz, tc = -ry, ma = -rx
    {1, 0, 0, 0, 0, 1, 0, -1, 0},    // +Y: sc = rx, tc = rz, ma = ry
    {1, 0, 0, 0, 0, -1, 0, 1, 0},    // -Y: sc = rx, tc = -rz, ma = -ry
    {1, 0, 0, 0, -1, 0, 0, 0, -1},   // +Z: sc = rx, tc = -ry, ma = rz
    {-1, 0, 0, 0, -1, 0, 0, 0, 1},   // -Z: sc = -rx, tc = -ry, ma = -rz
};

Result<unsigned> Compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    glDeleteShader(s);
    return Internal(std::string("GL shader compile failed: ") + log);
  }
  return s;
}

Result<unsigned> Link(const char* vs, const char* fs) {
  OM_ASSIGN_OR_RETURN(unsigned v, Compile(GL_VERTEX_SHADER, vs));
  OM_ASSIGN_OR_RETURN(unsigned f, Compile(GL_FRAGMENT_SHADER, fs));
  const GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    glDeleteProgram(p);
    return Internal(std::string("GL program link failed: ") + log);
  }
  return p;
}

Status GlError(const char* where) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return Status::Ok();
  return Internal(std::string("GL error 0x") + std::to_string(e) + " in " + where);
}

}  // namespace

Result<std::unique_ptr<GlOmniRenderer>> GlOmniRenderer::Create(const Scene& scene,
                                                               const ShadingLights& lights,
                                                               const std::vector<float>& table,
                                                               const Config& config) {
  std::unique_ptr<GlOmniRenderer> r(new GlOmniRenderer());
  r->config_ = config;
  r->lights_ = lights;
  r->background_ = scene.background;
  while (glGetError() != GL_NO_ERROR) {
  }
  OM_ASSIGN_OR_RETURN(r->face_program_, Link(kFaceVs, kFaceFs));
  OM_ASSIGN_OR_RETURN(r->final_program_, Link(kFinalVs, kFinalFs));

  // Scene textures.
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (const Texture& t : scene.textures) {
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, t.width, t.height, 0, GL_RGB, GL_UNSIGNED_BYTE, t.rgb.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    if (config.mipmaps) {
      glGenerateMipmap(GL_TEXTURE_2D);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    } else {
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    }
    r->textures_.push_back(tex);
  }
  for (const Material& m : scene.materials) {
    r->material_colors_.push_back(m.color);
    r->material_texture_.push_back(m.texture.empty() ? -1 : scene.TextureIndex(m.texture));
  }

  // Vertices grouped by material: position, normal, uv (8 floats).
  const SceneMesh& g = scene.mesh;
  std::vector<float> verts;
  verts.reserve(g.triangles.size() * 24);
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    Batch b{static_cast<int>(m), static_cast<int>(verts.size() / 8), 0};
    for (size_t i = 0; i < g.triangles.size(); ++i) {
      if (g.triangle_material[i] != static_cast<int32_t>(m)) continue;
      for (uint32_t v : g.triangles[i]) {
        verts.insert(verts.end(), g.positions[v].begin(), g.positions[v].end());
        verts.insert(verts.end(), g.normals[v].begin(), g.normals[v].end());
        verts.insert(verts.end(), g.uvs[v].begin(), g.uvs[v].end());
      }
      b.count += 3;
    }
    if (b.count > 0) r->batches_.push_back(b);
  }
  glGenVertexArrays(1, &r->vao_);
  glBindVertexArray(r->vao_);
  glGenBuffers(1, &r->vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, r->vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(float)), verts.data(), GL_STATIC_DRAW);
  for (int a = 0; a < 3; ++a) {
    glEnableVertexAttribArray(a);
    const int size = a == 2 ? 2 : 3;
    glVertexAttribPointer(a, size, GL_FLOAT, GL_FALSE, 8 * sizeof(float),
                          reinterpret_cast<const void*>(static_cast<uintptr_t>(a * 3 * sizeof(float))));
  }
  glBindVertexArray(0);
  glGenVertexArrays(1, &r->empty_vao_);

  // Cube map + depth.
  const int n = config.cube_px;
  glGenTextures(1, &r->cube_tex_);
  glBindTexture(GL_TEXTURE_CUBE_MAP, r->cube_tex_);
  for (int f = 0; f < 6; ++f) {
    glTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f, 0, GL_RGBA8, n, n, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  }
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
  glGenRenderbuffers(1, &r->depth_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, r->depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, n, n);
  glGenFramebuffers(1, &r->cube_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, r->cube_fbo_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, r->depth_rb_);

  // Direction table and output.
  glGenTextures(1, &r->table_tex_);
  glBindTexture(GL_TEXTURE_2D, r->table_tex_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, config.width, config.height, 0, GL_RGBA, GL_FLOAT, table.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glGenTextures(1, &r->out_tex_);
  glBindTexture(GL_TEXTURE_2D, r->out_tex_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, config.width, config.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glGenFramebuffers(1, &r->out_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, r->out_fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r->out_tex_, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    return Internal("GL: output framebuffer incomplete");
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);

  // A face is rendered when some pixel's direction selects it, or lies within
  // two texels of it (seamless bilinear lookups near an edge read both faces).
  const float margin = 1.0f - 2.0f / static_cast<float>(n);
  for (size_t i = 0; i + 3 < table.size(); i += 4) {
    if (table[i + 3] < 0.5f) continue;
    const float d[3] = {table[i], table[i + 1], table[i + 2]};
    const float m = std::max({std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2])});
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(d[a]) >= margin * m) r->face_used_[2 * a + (d[a] >= 0 ? 0 : 1)] = true;
    }
  }
  r->rgba_.resize(static_cast<size_t>(config.width) * config.height * 4);
  OM_RETURN_IF_ERROR(GlError("renderer setup"));
  return r;
}

GlOmniRenderer::~GlOmniRenderer() {
  glDeleteFramebuffers(1, &out_fbo_);
  glDeleteFramebuffers(1, &cube_fbo_);
  glDeleteRenderbuffers(1, &depth_rb_);
  glDeleteTextures(1, &cube_tex_);
  glDeleteTextures(1, &table_tex_);
  glDeleteTextures(1, &out_tex_);
  if (!textures_.empty()) glDeleteTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
  glDeleteBuffers(1, &vbo_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteVertexArrays(1, &empty_vao_);
  glDeleteProgram(face_program_);
  glDeleteProgram(final_program_);
}

int GlOmniRenderer::faces_rendered() const {
  int n = 0;
  for (bool u : face_used_) n += u ? 1 : 0;
  return n;
}

Status GlOmniRenderer::Render(const Vec3f& c, double yaw_WQ, uint8_t* rgb) {
  // p_Q = Rz(-yaw) (p_W - c).
  const float cy = static_cast<float>(std::cos(yaw_WQ)), sy = static_cast<float>(std::sin(yaw_WQ));
  const float R_QW[9] = {cy, sy, 0, -sy, cy, 0, 0, 0, 1};
  const float pa = -(kFar + kNear) / (kFar - kNear), pb = -2 * kFar * kNear / (kFar - kNear);

  glUseProgram(face_program_);
  const GLint loc_mvp = glGetUniformLocation(face_program_, "u_mvp");
  const GLint loc_color = glGetUniformLocation(face_program_, "u_color");
  const GLint loc_textured = glGetUniformLocation(face_program_, "u_textured");
  glUniform3f(glGetUniformLocation(face_program_, "u_eye"), c[0], c[1], c[2]);
  glUniform1i(glGetUniformLocation(face_program_, "u_tex"), 0);
  glUniform3fv(glGetUniformLocation(face_program_, "u_ambient"), 1, lights_.ambient.data());
  glUniform1f(glGetUniformLocation(face_program_, "u_exposure"), lights_.exposure);
  glUniform1f(glGetUniformLocation(face_program_, "u_inv_falloff2"), 1.0f / (kLightFalloffM * kLightFalloffM));
  const int nl = static_cast<int>(lights_.lamps.size());
  std::vector<float> lp, lr;
  int npoint = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& l : lights_.lamps) {
      if (l.directional != (pass == 1)) continue;
      lp.insert(lp.end(), {l.position_or_direction[0], l.position_or_direction[1],
                           l.position_or_direction[2], 0.0f});
      lr.insert(lr.end(), l.radiance.begin(), l.radiance.end());
      npoint += pass == 0 ? 1 : 0;
    }
  }
  glUniform1i(glGetUniformLocation(face_program_, "u_npoint"), npoint);
  glUniform1i(glGetUniformLocation(face_program_, "u_ndir"), nl - npoint);
  if (nl > 0) {
    glUniform4fv(glGetUniformLocation(face_program_, "u_lamp_pos"), nl, lp.data());
    glUniform3fv(glGetUniformLocation(face_program_, "u_lamp_rad"), nl, lr.data());
  }

  glBindFramebuffer(GL_FRAMEBUFFER, cube_fbo_);
  glViewport(0, 0, config_.cube_px, config_.cube_px);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glClearColor(background_[0], background_[1], background_[2], 1);
  glBindVertexArray(vao_);
  glActiveTexture(GL_TEXTURE0);
  for (int f = 0; f < 6; ++f) {
    if (!face_used_[f]) continue;
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_CUBE_MAP_POSITIVE_X + f, cube_tex_, 0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    // V = F * R_QW * T(-c); MVP = P * V (column-major).
    float V[9];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        V[i * 3 + j] = kFaceRows[f][i * 3] * R_QW[j] + kFaceRows[f][i * 3 + 1] * R_QW[3 + j] +
                       kFaceRows[f][i * 3 + 2] * R_QW[6 + j];
      }
    }
    float t[3];
    for (int i = 0; i < 3; ++i) t[i] = -(V[i * 3] * c[0] + V[i * 3 + 1] * c[1] + V[i * 3 + 2] * c[2]);
    // Rows of P * [V t; 0 1]: x, y unchanged; z' = pa z + pb; w' = -z.
    float M[16];
    for (int j = 0; j < 3; ++j) {
      M[j * 4 + 0] = V[0 * 3 + j];
      M[j * 4 + 1] = V[1 * 3 + j];
      M[j * 4 + 2] = pa * V[2 * 3 + j];
      M[j * 4 + 3] = -V[2 * 3 + j];
    }
    M[12] = t[0];
    M[13] = t[1];
    M[14] = pa * t[2] + pb;
    M[15] = -t[2];
    glUniformMatrix4fv(loc_mvp, 1, GL_FALSE, M);
    for (const Batch& b : batches_) {
      const int tex = material_texture_[b.material];
      glUniform3fv(loc_color, 1, material_colors_[b.material].data());
      glUniform1i(loc_textured, tex >= 0 ? 1 : 0);
      if (tex >= 0) glBindTexture(GL_TEXTURE_2D, textures_[tex]);
      glDrawArrays(GL_TRIANGLES, b.first, b.count);
    }
  }

  glBindFramebuffer(GL_FRAMEBUFFER, out_fbo_);
  glViewport(0, 0, config_.width, config_.height);
  glDisable(GL_DEPTH_TEST);
  glUseProgram(final_program_);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, table_tex_);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_CUBE_MAP, cube_tex_);
  glUniform1i(glGetUniformLocation(final_program_, "u_table"), 0);
  glUniform1i(glGetUniformLocation(final_program_, "u_cube"), 1);
  glBindVertexArray(empty_vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, config_.width, config_.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba_.data());
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  OM_RETURN_IF_ERROR(GlError("omni render"));
  const size_t n = static_cast<size_t>(config_.width) * config_.height;
  for (size_t i = 0; i < n; ++i) {
    rgb[i * 3] = rgba_[i * 4];
    rgb[i * 3 + 1] = rgba_[i * 4 + 1];
    rgb[i * 3 + 2] = rgba_[i * 4 + 2];
  }
  return Status::Ok();
}

}  // namespace omnimerge::render
