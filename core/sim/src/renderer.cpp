#include "decant/sim/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/raycast/container_view.h"
#include "decant/raycast/scene.h"
#include "decant/sensors/regions.h"

namespace decant::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint8_t kNothing = 0, kTable = 1, kTarget = 2, kSource = 3, kStream = 4;

geometry::TriangleMesh Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  geometry::TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                            (i & 4) ? hi.z() : lo.z());
  }
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  if (m.SignedVolume() < 0) m.FlipOrientation();
  return m;
}

// A tube of radius r_i along the polyline (open ends: it only has to be seen).
geometry::TriangleMesh Tube(const std::vector<StreamPoint>& line);

geometry::TriangleMesh Tubes(const std::vector<std::vector<StreamPoint>>& lines) {
  geometry::TriangleMesh all;
  for (const auto& line : lines)
    all.Append(Tube(line));
  return all;
}

geometry::TriangleMesh Tube(const std::vector<StreamPoint>& line) {
  constexpr int kSides = 8;
  geometry::TriangleMesh m;
  if (line.size() < 2) return m;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const Eigen::Vector3d a = line[i == 0 ? 0 : i - 1].p_W;
    const Eigen::Vector3d b = line[std::min(i + 1, line.size() - 1)].p_W;
    Eigen::Vector3d t = b - a;
    if (t.norm() < 1e-9) t = Eigen::Vector3d::UnitZ();
    t.normalize();
    Eigen::Vector3d u = t.cross(Eigen::Vector3d::UnitX());
    if (u.norm() < 1e-6) u = t.cross(Eigen::Vector3d::UnitY());
    u.normalize();
    const Eigen::Vector3d v = t.cross(u);
    for (int k = 0; k < kSides; ++k) {
      const double phi = 2.0 * M_PI * k / kSides;
      m.vertices.push_back(line[i].p_W +
                           line[i].radius_m * (std::cos(phi) * u + std::sin(phi) * v));
    }
  }
  for (int i = 0; i + 1 < static_cast<int>(line.size()); ++i) {
    for (int k = 0; k < kSides; ++k) {
      const int kn = (k + 1) % kSides;
      const int a = i * kSides + k, b = i * kSides + kn, c = (i + 1) * kSides + kn,
                d = (i + 1) * kSides + k;
      m.triangles.emplace_back(a, c, b);
      m.triangles.emplace_back(a, d, c);
    }
  }
  return m;
}

// 8-bit sRGB from linear, through a table.
class Gamma {
 public:
  Gamma() {
    for (int i = 0; i < kSize; ++i) {
      table_[i] = static_cast<std::uint8_t>(
          std::lround(255.0 * std::pow(i / double(kSize - 1), 1.0 / 2.2)));
    }
  }
  std::uint8_t operator()(float linear) const {
    const int i = static_cast<int>(std::clamp(linear, 0.0f, 1.0f) * (kSize - 1) + 0.5f);
    return table_[i];
  }

 private:
  static constexpr int kSize = 4096;
  std::array<std::uint8_t, kSize> table_;
};

// A fixed table of standard normal samples: noise for millions of pixels a frame, at the cost of
// a lookup, drawn deterministically from the sequence's seed.
class NoiseTable {
 public:
  explicit NoiseTable(std::uint64_t seed) : values_(kSize) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (auto& v : values_)
      v = normal(rng);
  }
  float operator()(std::uint64_t i) const { return values_[i & (kSize - 1)]; }

 private:
  static constexpr std::uint64_t kSize = 1u << 20;
  std::vector<float> values_;
};

struct CameraCache {
  sensors::Camera camera;
  int width = 0, height = 0;
  Eigen::Vector3f origin;
  std::vector<Eigen::Vector3f> dir;
  std::vector<float> t;
  std::vector<std::uint8_t> object;
  std::vector<Eigen::Vector3f> normal;
  std::vector<float> t_cavity;  // where the ray enters the target's cavity, if it looks in
  std::vector<float> z_per_t;
  std::vector<int> inner;      // pixels that look into the cavity
  std::vector<int> outer;      // pixels on the target's outside
  cv::Mat static_colour;       // CV_32FC3, linear RGB (RGB camera)
  cv::Mat static_temperature;  // CV_32FC1, Celsius (thermal camera)
  std::uint64_t salt = 0;
};

}  // namespace

struct Renderer::Impl {
  SimConfig config;
  SceneSample sample;
  const geometry::Container& target;
  const geometry::Container& source;
  Eigen::Isometry3d X_WR;
  std::uint64_t seed;
  raycast::Scene static_scene;
  raycast::Scene cavity_scene;
  CameraCache rgb;
  CameraCache thermal;
  Gamma gamma;
  NoiseTable noise;
  Eigen::Vector3f light;
  Eigen::AlignedBox3d source_box_S;

  Impl(const SimConfig& c, const Rig& rig, const SceneSample& s, const geometry::Container& t,
       const geometry::Container& src, std::uint64_t sd)
      : config(c),
        sample(s),
        target(t),
        source(src),
        X_WR(rig.X_WR()),
        seed(sd),
        noise(sd ^ 0x5DEECE66DULL) {
    light = s.light_direction_W.normalized().cast<float>();
    static_scene.AddMesh(Box(Eigen::Vector3d(-0.6, -0.7, -0.03), Eigen::Vector3d(0.9, 0.7, 0.0)));
    static_scene.AddMesh(target.solid(), X_WR);
    static_scene.Commit();
    cavity_scene.AddMesh(target.cavity().surface(), X_WR);
    cavity_scene.Commit();
    source_box_S = source.solid().Bounds();
    Prepare(rig.rgb_camera(), &rgb, 0x52474231ULL);
    Prepare(rig.thermal_camera(), &thermal, 0x54484d31ULL);
    ShadeStatic();
  }

  Eigen::Vector3f TableAlbedo(const Eigen::Vector3f& p) const {
    const float grain = 0.92f + 0.08f * std::sin(2.0f * float(M_PI) *
                                                 (p.x() * 9.0f + 0.3f * std::sin(p.y() * 7.0f)));
    return sample.table_colour.cast<float>() * grain;
  }

  float Lambert(const Eigen::Vector3f& n) const {
    return float(sample.ambient) + float(sample.light_intensity) * std::max(0.0f, n.dot(light));
  }

  void Prepare(const sensors::Camera& camera, CameraCache* c, std::uint64_t salt) {
    c->camera = camera;
    c->salt = salt;
    c->width = camera.intrinsics.width;
    c->height = camera.intrinsics.height;
    const int n = c->width * c->height;
    c->origin = camera.X_WC.translation().cast<float>();
    c->dir.resize(n);
    c->z_per_t.resize(n);
    std::vector<raycast::Ray> rays(n);
    for (int v = 0; v < c->height; ++v) {
      for (int u = 0; u < c->width; ++u) {
        const int i = v * c->width + u;
        const Eigen::Vector3d d_C((u - camera.intrinsics.cx) / camera.intrinsics.fx,
                                  (v - camera.intrinsics.cy) / camera.intrinsics.fy, 1.0);
        c->z_per_t[i] = static_cast<float>(1.0 / d_C.norm());
        c->dir[i] = (camera.X_WC.linear() * d_C.normalized()).cast<float>();
        rays[i].origin = c->origin;
        rays[i].direction = c->dir[i];
      }
    }
    std::vector<raycast::Hit> hits(n), cavity(n);
    static_scene.CastBatch(rays, hits);
    cavity_scene.CastBatch(rays, cavity);
    c->t.resize(n);
    c->object.resize(n);
    c->normal.resize(n);
    c->t_cavity.assign(n, kInf);
    for (int i = 0; i < n; ++i) {
      c->t[i] = hits[i].t;
      c->normal[i] = hits[i].normal;
      c->object[i] = !hits[i].hit() ? kNothing : (hits[i].mesh == 0 ? kTable : kTarget);
      // Looking in: the ray enters the cavity (through its opening) no later than it meets the
      // container.
      if (c->object[i] == kTarget && raycast::LooksInside(rays[i], hits[i], cavity[i])) {
        c->t_cavity[i] = cavity[i].t;
        c->inner.push_back(i);
      } else if (c->object[i] == kTarget) {
        c->outer.push_back(i);
      }
    }
  }

  void ShadeStatic() {
    const float room = float(config.thermal.room_temperature_c);
    rgb.static_colour.create(rgb.height, rgb.width, CV_32FC3);
    for (int i = 0; i < rgb.width * rgb.height; ++i) {
      Eigen::Vector3f colour(0.33f, 0.34f, 0.37f);
      if (rgb.object[i] != kNothing) {
        const Eigen::Vector3f p = rgb.origin + rgb.t[i] * rgb.dir[i];
        const Eigen::Vector3f& n = rgb.normal[i];
        Eigen::Vector3f albedo;
        if (rgb.object[i] == kTable) {
          albedo = TableAlbedo(p);
        } else {
          albedo =
              (rgb.t_cavity[i] < kInf ? sample.target_inner : sample.target_outer).cast<float>();
        }
        colour = albedo * Lambert(n);
        if (rgb.object[i] == kTarget) {
          const Eigen::Vector3f half = (light - rgb.dir[i]).normalized();
          colour += Eigen::Vector3f::Constant(0.18f * float(sample.light_intensity) *
                                              std::pow(std::max(0.0f, n.dot(half)), 40.0f));
        }
      }
      rgb.static_colour.at<cv::Vec3f>(i) = cv::Vec3f(colour.x(), colour.y(), colour.z());
    }
    thermal.static_temperature.create(thermal.height, thermal.width, CV_32FC1);
    const float variation = float(config.thermal.room_variation_c);
    for (int i = 0; i < thermal.width * thermal.height; ++i) {
      float temperature = room - 1.0f;  // the far room
      if (thermal.object[i] == kTable) {
        const Eigen::Vector3f p = thermal.origin + thermal.t[i] * thermal.dir[i];
        temperature = room + variation * std::sin(p.x() * 3.0f + 0.4f) * std::cos(p.y() * 2.0f);
      } else if (thermal.object[i] == kTarget) {
        temperature = room;
      }
      thermal.static_temperature.at<float>(i) = temperature;
    }
  }

  // The pixel box that the moving things (the source cup and the stream) can cover.
  cv::Rect DynamicBox(const CameraCache& c, const RenderState& s,
                      const geometry::TriangleMesh& stream) const {
    std::vector<Eigen::Vector3d> points;
    for (int k = 0; k < 8; ++k)
      points.push_back(s.X_WS *
                       source_box_S.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
    for (const auto& v : stream.vertices)
      points.push_back(v);
    double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
    for (const auto& p : points) {
      double z = 0.0;
      const Eigen::Vector2d px = c.camera.Project(p, &z);
      if (!(z > 0.01)) return cv::Rect(0, 0, c.width, c.height);
      u0 = std::min(u0, px.x());
      v0 = std::min(v0, px.y());
      u1 = std::max(u1, px.x());
      v1 = std::max(v1, px.y());
    }
    const cv::Rect box(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2,
                       static_cast<int>(std::ceil(u1 - u0)) + 5,
                       static_cast<int>(std::ceil(v1 - v0)) + 5);
    return box & cv::Rect(0, 0, c.width, c.height);
  }

  // The nearest moving thing seen by each pixel of `box`.
  void TraceDynamic(const CameraCache& c, const raycast::Scene& scene, const cv::Rect& box,
                    std::vector<raycast::Hit>* hits) const {
    std::vector<raycast::Ray> rays(static_cast<std::size_t>(box.area()));
    for (int v = 0; v < box.height; ++v) {
      for (int u = 0; u < box.width; ++u) {
        const int i = (box.y + v) * c.width + box.x + u;
        auto& r = rays[static_cast<std::size_t>(v) * box.width + u];
        r.origin = c.origin;
        r.direction = c.dir[i];
      }
    }
    hits->resize(rays.size());
    scene.CastBatch(rays, *hits);
  }

  cv::Mat Shift(const cv::Mat& image, double dx, double dy, int interpolation) const {
    if (dx == 0.0 && dy == 0.0) return image;
    const cv::Matx23d m(1, 0, dx, 0, 1, dy);
    cv::Mat out;
    cv::warpAffine(image, out, m, image.size(), interpolation, cv::BORDER_REPLICATE);
    return out;
  }

  RenderedImages Render(const RenderState& s) const {
    // The moving world for this frame.
    raycast::Scene dynamic;
    dynamic.AddMesh(source.solid(), s.X_WS);
    const geometry::TriangleMesh stream = Tubes(s.stream);
    const int stream_mesh = stream.empty() ? -1 : dynamic.AddMesh(stream);
    dynamic.Commit();

    std::mt19937_64 rng(seed ^
                        (0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(s.frame_index + 1)));
    std::normal_distribution<double> jitter(0.0, config.rig.camera_jitter_px);
    RenderedImages out;
    RenderRgb(s, dynamic, stream, stream_mesh, rng, &out);
    const double dx = jitter(rng), dy = jitter(rng);
    out.rgb = Shift(out.rgb, dx, dy, cv::INTER_LINEAR);
    out.depth_mm = Shift(out.depth_mm, dx, dy, cv::INTER_NEAREST);
    out.truth_mask = Shift(out.truth_mask, dx, dy, cv::INTER_NEAREST);
    out.thermal = RenderThermal(s, dynamic, stream, stream_mesh, rng);
    out.thermal = Shift(out.thermal, jitter(rng), jitter(rng), cv::INTER_LINEAR);
    return out;
  }

  bool SeesLiquid(const CameraCache& c, int i, const RenderState& s, float* t_liquid) const {
    if (s.target_ml <= 0.05) return false;
    const Eigen::Vector3f& d = c.dir[i];
    if (d.z() >= 0.0f) return false;
    const float t = (float(s.target_surface_z_W) - c.origin.z()) / d.z();
    if (t < c.t_cavity[i] - 1e-4f || t > c.t[i] + 1e-4f) return false;
    *t_liquid = t;
    return true;
  }

  void RenderRgb(const RenderState& s, const raycast::Scene& dynamic,
                 const geometry::TriangleMesh& stream, int stream_mesh, std::mt19937_64& rng,
                 RenderedImages* out) const {
    const CameraCache& c = rgb;
    cv::Mat colour = c.static_colour.clone();
    std::vector<float> visible_t(c.t);
    cv::Mat mask(c.height, c.width, CV_8UC1, cv::Scalar(0));
    const float tint_dark = float(sample.liquid_darkening);
    const Eigen::Vector3f tint = sample.liquid_tint.cast<float>();
    const float activity = 0.4f + 0.6f * std::min(1.0f, float(s.flow_ml_s) / 15.0f);
    const float amp = float(config.appearance.refraction_px) * activity;
    const float time = float(s.time_s);

    for (int i : c.inner) {
      float t = 0.0f;
      if (!SeesLiquid(c, i, s, &t)) continue;
      const Eigen::Vector3f p = c.origin + t * c.dir[i];
      const int u = i % c.width, v = i / c.width;
      const float du =
          amp * std::sin(p.x() * 180.0f + time * 6.0f) * std::cos(p.y() * 150.0f - time * 4.5f);
      const float dv =
          amp * std::cos(p.x() * 160.0f - time * 5.0f) * std::sin(p.y() * 170.0f + time * 3.7f);
      const int su = std::clamp(static_cast<int>(std::lround(u + du)), 0, c.width - 1);
      const int sv = std::clamp(static_cast<int>(std::lround(v + dv)), 0, c.height - 1);
      const cv::Vec3f below = c.static_colour.at<cv::Vec3f>(sv, su);
      const Eigen::Vector3f n =
          Eigen::Vector3f(0.06f * std::sin(p.x() * 210.0f + time * 7.0f),
                          0.06f * std::cos(p.y() * 190.0f - time * 6.0f), 1.0f)
              .normalized();
      const Eigen::Vector3f half = (light - c.dir[i]).normalized();
      const float spec = float(config.appearance.specular * sample.light_intensity) *
                         std::pow(std::max(0.0f, n.dot(half)), 60.0f);
      cv::Vec3f& px = colour.at<cv::Vec3f>(i);
      for (int k = 0; k < 3; ++k)
        px[k] = tint_dark * tint[k] * below[k] + 0.03f + spec;
      visible_t[i] = t;
      mask.at<std::uint8_t>(i) = 255;
    }

    const cv::Rect box = DynamicBox(c, s, stream);
    std::vector<raycast::Hit> hits;
    TraceDynamic(c, dynamic, box, &hits);
    std::vector<std::uint8_t> depth_object(c.object);
    std::vector<float> depth_t(c.t);
    std::vector<Eigen::Vector3f> depth_normal(c.normal);
    for (int v = 0; v < box.height; ++v) {
      for (int u = 0; u < box.width; ++u) {
        const raycast::Hit& h = hits[static_cast<std::size_t>(v) * box.width + u];
        const int i = (box.y + v) * c.width + box.x + u;
        if (!h.hit() || !(h.t < visible_t[i])) continue;
        cv::Vec3f& px = colour.at<cv::Vec3f>(i);
        if (h.mesh == stream_mesh) {
          const Eigen::Vector3f half = (light - c.dir[i]).normalized();
          const float spec = float(config.appearance.specular * sample.light_intensity) *
                             std::pow(std::max(0.0f, h.normal.dot(half)), 30.0f);
          const float lit = Lambert(h.normal) * 0.8f;
          for (int k = 0; k < 3; ++k)
            px[k] = 0.55f * px[k] + 0.45f * tint[k] * lit + spec;
          mask.at<std::uint8_t>(i) = 255;
          visible_t[i] = h.t;
        } else {
          const Eigen::Vector3f c3 = sample.source_colour.cast<float>() * Lambert(h.normal);
          px = cv::Vec3f(c3.x(), c3.y(), c3.z());
          mask.at<std::uint8_t>(i) = 0;
          visible_t[i] = h.t;
          if (h.t < depth_t[i]) {
            depth_t[i] = h.t;
            depth_object[i] = kSource;
            depth_normal[i] = h.normal;
          }
        }
      }
    }

    // Sensor: noise, 8-bit BGR.
    out->rgb.create(c.height, c.width, CV_8UC3);
    const float sigma = float(sample.rgb_sigma / 255.0);
    std::uint64_t k = rng();
    for (int i = 0; i < c.width * c.height; ++i) {
      const cv::Vec3f& px = colour.at<cv::Vec3f>(i);
      cv::Vec3b& o = out->rgb.at<cv::Vec3b>(i);
      o[2] = gamma(px[0] + sigma * noise(k++));
      o[1] = gamma(px[1] + sigma * noise(k++));
      o[0] = gamma(px[2] + sigma * noise(k++));
    }
    out->truth_mask = mask;

    // Depth: what the structured light sees (water is invisible to it), with Kinect-like noise.
    out->depth_mm.create(c.height, c.width, CV_16UC1);
    const float scale = float(sample.depth_noise_scale);
    for (int i = 0; i < c.width * c.height; ++i) {
      std::uint16_t mm = 0;
      if (depth_object[i] != kNothing && std::abs(depth_normal[i].dot(c.dir[i])) > 0.1f) {
        const float z = depth_t[i] * c.z_per_t[i];
        const float sd = scale * (0.0012f + 0.0019f * (z - 0.4f) * (z - 0.4f));
        const float noisy = z + sd * noise(k++);
        mm = static_cast<std::uint16_t>(std::clamp(std::lround(noisy * 1000.0f), 0L, 65535L));
      }
      out->depth_mm.at<std::uint16_t>(i) = mm;
    }
  }

  cv::Mat RenderThermal(const RenderState& s, const raycast::Scene& dynamic,
                        const geometry::TriangleMesh& stream, int stream_mesh,
                        std::mt19937_64& rng) const {
    const CameraCache& c = thermal;
    const auto& th = config.thermal;
    const float room = float(th.room_temperature_c);
    cv::Mat temperature = c.static_temperature.clone();
    const float liquid = float(s.target_temperature_c);
    const float fill = float(std::clamp(s.target_ml / target.cavity().capacity_ml(), 0.0, 1.0));
    for (int i : c.outer)
      temperature.at<float>(i) = room + float(th.outer_wall_fraction) * fill * (liquid - room);
    std::vector<float> visible_t(c.t);
    const float base_z = float(X_WR.translation().z());
    for (int i : c.inner) {
      float t = 0.0f;
      if (SeesLiquid(c, i, s, &t)) {
        temperature.at<float>(i) = liquid;
        visible_t[i] = t;
      } else {
        const float z_R = c.origin.z() + c.t[i] * c.dir[i].z() - base_z;
        temperature.at<float>(i) = z_R < float(s.wetted_height_m)
                                       ? room + float(th.wetted_wall_fraction) * (liquid - room)
                                       : room + 0.3f;
      }
    }
    const cv::Rect box = DynamicBox(c, s, stream);
    std::vector<raycast::Hit> hits;
    TraceDynamic(c, dynamic, box, &hits);
    const float source_wall =
        room + float(th.source_wall_fraction) * (float(s.source_temperature_c) - room);
    for (int v = 0; v < box.height; ++v) {
      for (int u = 0; u < box.width; ++u) {
        const raycast::Hit& h = hits[static_cast<std::size_t>(v) * box.width + u];
        const int i = (box.y + v) * c.width + box.x + u;
        if (!h.hit() || !(h.t < visible_t[i])) continue;
        temperature.at<float>(i) =
            h.mesh == stream_mesh ? float(s.source_temperature_c) - 1.0f : source_wall;
      }
    }
    cv::GaussianBlur(temperature, temperature, cv::Size(0, 0), sample.thermal_blur_px);
    cv::Mat raw(c.height, c.width, CV_16UC1);
    const float sigma = float(sample.thermal_sigma_c);
    std::uint64_t k = rng();
    for (int i = 0; i < c.width * c.height; ++i) {
      const float kelvin = temperature.at<float>(i) + sigma * noise(k++) + 273.15f;
      raw.at<std::uint16_t>(i) = static_cast<std::uint16_t>(
          std::clamp(std::lround(kelvin / float(kThermalKelvinPerCount)), 0L, 65535L));
    }
    return raw;
  }
};

Renderer::Renderer(const SimConfig& config, const Rig& rig, const SceneSample& sample,
                   const geometry::Container& target, const geometry::Container& source,
                   std::uint64_t seed)
    : impl_(std::make_unique<Impl>(config, rig, sample, target, source, seed)) {}

Renderer::~Renderer() = default;

RenderedImages Renderer::Render(const RenderState& state) const {
  return impl_->Render(state);
}

cv::Mat Renderer::TargetRegions() const {
  const CameraCache& c = impl_->rgb;
  cv::Mat regions(c.height, c.width, CV_8UC1, cv::Scalar(0));
  for (int i : c.outer)
    regions.at<std::uint8_t>(i) = sensors::kRegionOuter;
  for (int i : c.inner)
    regions.at<std::uint8_t>(i) = sensors::kRegionInner;
  return regions;
}

}  // namespace decant::sim
