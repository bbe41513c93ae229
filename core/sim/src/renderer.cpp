#include "decant/sim/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <span>
#include <type_traits>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/cpu_clones.h"
#include "decant/base/error.h"
#include "decant/raycast/container_view.h"
#include "decant/raycast/scene.h"
#include "decant/sensors/regions.h"

namespace decant::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint8_t kNothing = 0, kTable = 1, kTarget = 2;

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
  cv::Mat static_rgb;          // CV_8UC3, sRGB BGR (RGB camera)
  cv::Mat static_depth_mm;     // CV_16UC1 (RGB camera: the depth is registered to it)
  cv::Mat static_temperature;  // CV_32FC1, Celsius (thermal camera)
  cv::Mat static_raw;          // static_temperature through the lens blur, in raw counts
  cv::Rect target_box;         // the pixels that see the target (inner or outer)
};

// What moves in one frame, as each camera sees it: the source cup (traced in its own frame,
// against a scene built once) and the stream (a small scene built per frame), each over its own
// screen box. hits[i] answers pixel i of the box, row by row.
struct Moving {
  cv::Rect box;
  std::vector<raycast::Hit> hits;
};

// Per camera, what a frame changed, to be undone at the next: Render is not reentrant.
struct Scratch {
  std::vector<cv::Vec3f> colour;  // linear RGB, the static colour where untouched
  std::vector<float> visible_t;   // distance to what the pixel sees
  std::vector<int> touched;
  cv::Mat temperature;  // Celsius (thermal camera): the static temperature outside `dirty`
  cv::Rect dirty;
  // The source cup's hits and the pose they were traced at, kept while it stands still.
  std::optional<Eigen::Matrix4d> source_pose;
  Moving source;
};

// One row of a bilinear shift's inner columns: o[j] from a[j], a[j + C], b[j] and b[j + C] with the
// four weights. Built for AVX2 beside any x86-64 (decant/base/cpu_clones.h: the same images bit
// for bit; a frame 1.73 -> 1.53 ms, decant-bench-sim --benchmark_filter=Render).
template <typename T, int C>
inline void MixRow(const T* __restrict a, const T* __restrict b, T* __restrict o, int from, int to,
                   float w00, float w01, float w10, float w11) {
  for (int j = from; j < to; ++j) {
    const float v = w00 * a[j] + w01 * a[j + C] + w10 * b[j] + w11 * b[j + C];
    o[j] = static_cast<T>(v + 0.5f);
  }
}

DECANT_AVX2_CLONES void MixRowBgr(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* o,
                                  int from, int to, float w00, float w01, float w10, float w11) {
  MixRow<std::uint8_t, 3>(a, b, o, from, to, w00, w01, w10, w11);
}

DECANT_AVX2_CLONES void MixRowCounts(const std::uint16_t* a, const std::uint16_t* b,
                                     std::uint16_t* o, int from, int to, float w00, float w01,
                                     float w10, float w11) {
  MixRow<std::uint16_t, 1>(a, b, o, from, to, w00, w01, w10, w11);
}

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
  raycast::Scene source_scene;  // the source cup in its own frame S
  CameraCache rgb;
  CameraCache thermal;
  mutable Scratch rgb_scratch;
  mutable Scratch thermal_scratch;
  Gamma gamma;
  Eigen::Vector3f light;
  Eigen::AlignedBox3d source_box_S;

  Impl(const SimConfig& c, const Rig& rig, const SceneSample& s, const geometry::Container& t,
       const geometry::Container& src, std::uint64_t sd)
      : config(c), sample(s), target(t), source(src), X_WR(rig.X_WR()), seed(sd) {
    light = s.light_direction_W.normalized().cast<float>();
    static_scene.AddMesh(Box(Eigen::Vector3d(-0.6, -0.7, -0.03), Eigen::Vector3d(0.9, 0.7, 0.0)));
    static_scene.AddMesh(target.solid(), X_WR);
    static_scene.Commit();
    cavity_scene.AddMesh(target.cavity().ViewSurface(), X_WR);
    cavity_scene.Commit();
    source_scene.AddMesh(source.solid());
    source_scene.Commit();
    source_box_S = source.solid().Bounds();
    // The two cameras' rays are set up side by side: a recording's start-up is mostly this and
    // the physics' volume tables (World builds the two side by side too).
    cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k) {
        if (k == 0) Prepare(rig.rgb_camera(), &rgb);
        if (k == 1) Prepare(rig.thermal_camera(), &thermal);
      }
    });
    ShadeStatic();
    for (auto [c, w] : {std::pair{&rgb, &rgb_scratch}, std::pair{&thermal, &thermal_scratch}}) {
      w->visible_t = c->t;
      if (c == &rgb)
        w->colour.assign(c->static_colour.begin<cv::Vec3f>(), c->static_colour.end<cv::Vec3f>());
      else
        w->temperature = c->static_temperature.clone();
    }
  }

  Eigen::Vector3f TableAlbedo(const Eigen::Vector3f& p) const {
    const float grain = 0.92f + 0.08f * std::sin(2.0f * float(M_PI) *
                                                 (p.x() * 9.0f + 0.3f * std::sin(p.y() * 7.0f)));
    return sample.table_colour.cast<float>() * grain;
  }

  float Lambert(const Eigen::Vector3f& n) const {
    return float(sample.ambient) + float(sample.light_intensity) * std::max(0.0f, n.dot(light));
  }

  void Prepare(const sensors::Camera& camera, CameraCache* c) {
    c->camera = camera;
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
      if (c->object[i] == kTarget) c->target_box |= cv::Rect(i % c->width, i / c->width, 1, 1);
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
    rgb.static_rgb.create(rgb.height, rgb.width, CV_8UC3);
    rgb.static_depth_mm.create(rgb.height, rgb.width, CV_16UC1);
    for (int i = 0; i < rgb.width * rgb.height; ++i) {
      const cv::Vec3f& px = rgb.static_colour.at<cv::Vec3f>(i);
      rgb.static_rgb.at<cv::Vec3b>(i) = cv::Vec3b(gamma(px[2]), gamma(px[1]), gamma(px[0]));
      rgb.static_depth_mm.at<std::uint16_t>(i) =
          rgb.object[i] == kNothing ? 0 : DepthMm(rgb, i, rgb.t[i], rgb.normal[i]);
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
    cv::Mat blurred;
    cv::GaussianBlur(thermal.static_temperature, blurred, cv::Size(0, 0), sample.thermal_blur_px);
    blurred.convertTo(thermal.static_raw, CV_16UC1, 1.0 / kThermalKelvinPerCount,
                      273.15 / kThermalKelvinPerCount);
  }

  // The points in camera `c`'s pixels; nothing when one is behind the camera.
  static std::optional<std::vector<Eigen::Vector2d>> Projected(
      const CameraCache& c, const std::vector<Eigen::Vector3d>& points) {
    std::vector<Eigen::Vector2d> pixels;
    pixels.reserve(points.size());
    for (const auto& p : points) {
      double z = 0.0;
      pixels.push_back(c.camera.Project(p, &z));
      if (!(z > 0.01)) return std::nullopt;
    }
    return pixels;
  }

  // The pixel box that the projected points cover, grown by two pixels; empty when there are
  // none, the whole image when a point is behind the camera.
  static cv::Rect ScreenBox(const CameraCache& c,
                            const std::optional<std::vector<Eigen::Vector2d>>& pixels) {
    const cv::Rect image(0, 0, c.width, c.height);
    if (!pixels) return image;
    if (pixels->empty()) return {};
    double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
    for (const auto& px : *pixels) {
      u0 = std::min(u0, px.x());
      v0 = std::min(v0, px.y());
      u1 = std::max(u1, px.x());
      v1 = std::max(v1, px.y());
    }
    const cv::Rect box(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2,
                       static_cast<int>(std::ceil(u1 - u0)) + 5,
                       static_cast<int>(std::ceil(v1 - v0)) + 5);
    return box & image;
  }

  // The source cup's hits. The same pose traces the same hits, so they are kept from the frame
  // before while the cup stands still (in a scripted pour, more than half the frames).
  const Moving& SourceHits(const CameraCache& c, const RenderState& s, Scratch& w) const {
    if (!w.source_pose || *w.source_pose != s.X_WS.matrix()) {
      w.source = TraceSource(c, s);
      w.source_pose = s.X_WS.matrix();
    }
    return w.source;
  }

  Moving TraceSource(const CameraCache& c, const RenderState& s) const {
    std::vector<Eigen::Vector3d> points;
    points.reserve(source.solid().vertices.size());
    for (const auto& v : source.solid().vertices)
      points.push_back(s.X_WS * v);
    const auto pixels = Projected(c, points);
    Moving m;
    m.box = ScreenBox(c, pixels);
    const Eigen::Isometry3f X_SW = s.X_WS.inverse().cast<float>();
    const Eigen::Matrix3f R_WS = s.X_WS.linear().cast<float>();
    const Eigen::Vector3f origin_S = X_SW * c.origin;
    Trace(c, source_scene, m.box, origin_S, X_SW.linear(), &m.hits, HullSpans(pixels, m.box));
    for (auto& h : m.hits) {
      if (h.hit()) h.normal = R_WS * h.normal;
    }
    return m;
  }

  // Per row of `box`, the columns [first, last) that the convex hull of the projected points
  // covers, grown by two pixels: a ray outside it cannot meet the points' solid (a solid projects
  // inside the hull of its vertices' projections). All of each row when a point is behind the
  // camera.
  static std::vector<std::pair<int, int>> HullSpans(
      const std::optional<std::vector<Eigen::Vector2d>>& pixels, const cv::Rect& box) {
    std::vector<std::pair<int, int>> spans(box.height, {0, box.width});
    if (!pixels) return spans;
    std::vector<cv::Point2f> projected;
    projected.reserve(pixels->size());
    for (const auto& px : *pixels)
      projected.emplace_back(static_cast<float>(px.x() - box.x),
                             static_cast<float>(px.y() - box.y));
    if (box.empty() || projected.size() < 3) return spans;
    std::vector<cv::Point2f> hull_f;
    cv::convexHull(projected, hull_f);
    std::vector<cv::Point> hull;
    for (const auto& p : hull_f)
      hull.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::Mat mask(box.size(), CV_8UC1, cv::Scalar(0));
    cv::fillConvexPoly(mask, hull, cv::Scalar(255));
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
    for (int v = 0; v < box.height; ++v) {
      const std::uint8_t* row = mask.ptr<std::uint8_t>(v);
      int first = 0, last = box.width;
      while (first < box.width && row[first] == 0)
        ++first;
      while (last > first && row[last - 1] == 0)
        --last;
      spans[v] = {first, last};
    }
    return spans;
  }

  Moving TraceStream(const CameraCache& c, const raycast::Scene* stream,
                     const geometry::TriangleMesh& mesh) const {
    Moving m;
    if (stream == nullptr) return m;
    m.box = ScreenBox(c, Projected(c, mesh.vertices));
    Trace(c, *stream, m.box, c.origin, Eigen::Matrix3f::Identity(), &m.hits);
    return m;
  }

  // Casts the camera's rays over `box` (only columns spans[v] of row v, when given; the others
  // miss), rotated by R into the scene's frame, from `origin`.
  void Trace(const CameraCache& c, const raycast::Scene& scene, const cv::Rect& box,
             const Eigen::Vector3f& origin, const Eigen::Matrix3f& R,
             std::vector<raycast::Hit>* hits,
             const std::vector<std::pair<int, int>>& spans = {}) const {
    hits->assign(static_cast<std::size_t>(box.area()), raycast::Hit{});
    const std::span<raycast::Hit> all(*hits);
    for (int v = 0; v < box.height; ++v) {
      const auto [first, last] = spans.empty() ? std::pair{0, box.width} : spans[v];
      if (last <= first) continue;
      const std::size_t row = static_cast<std::size_t>(v) * box.width;
      scene.CastFan(origin, R,
                    std::span<const Eigen::Vector3f>(
                        c.dir.data() + (box.y + v) * c.width + box.x + first, last - first),
                    all.subspan(row + first, last - first));
    }
  }

  // The image moved by (dx, dy) pixels: out(x, y) = image(x - dx, y - dy), edges replicated.
  // Nearest: a move of less than half a pixel moves nothing. Linear: bilinear weights, the same
  // for every pixel, so one pass of four multiply-adds (a general warp costs several times more).
  static cv::Mat Shift(const cv::Mat& image, double dx, double dy, int interpolation) {
    if (dx == 0.0 && dy == 0.0) return image;
    if (interpolation == cv::INTER_NEAREST) {
      if (std::abs(dx) < 0.5 && std::abs(dy) < 0.5) return image;
      const cv::Matx23d m(1, 0, dx, 0, 1, dy);
      cv::Mat out;
      cv::warpAffine(image, out, m, image.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
      return out;
    }
    if (image.type() == CV_8UC3) return ShiftLinear<std::uint8_t, 3>(image, dx, dy);
    DECANT_DEMAND(image.type() == CV_16UC1);
    return ShiftLinear<std::uint16_t, 1>(image, dx, dy);
  }

  template <typename T, int C>
  static cv::Mat ShiftLinear(const cv::Mat& image, double dx, double dy) {
    const int w = image.cols, h = image.rows;
    const int ix = static_cast<int>(std::floor(-dx)), iy = static_cast<int>(std::floor(-dy));
    const float fx = static_cast<float>(-dx - ix), fy = static_cast<float>(-dy - iy);
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    cv::Mat out(image.size(), image.type());
    // Columns x whose neighbours x + ix and x + ix + 1 are both inside: no clamping there.
    const int x0 = std::clamp(-ix, 0, w), x1 = std::clamp(w - 1 - ix, x0, w);
    for (int y = 0; y < h; ++y) {
      const T* r0 = image.ptr<T>(std::clamp(y + iy, 0, h - 1));
      const T* r1 = image.ptr<T>(std::clamp(y + iy + 1, 0, h - 1));
      T* o = out.ptr<T>(y);
      auto mix = [&](int x, int c0, int c1) {
        for (int k = 0; k < C; ++k) {
          const float v = w00 * r0[c0 * C + k] + w01 * r0[c1 * C + k] + w10 * r1[c0 * C + k] +
                          w11 * r1[c1 * C + k];
          o[x * C + k] = static_cast<T>(v + 0.5f);
        }
      };
      for (int x = 0; x < x0; ++x)
        mix(x, std::clamp(x + ix, 0, w - 1), std::clamp(x + ix + 1, 0, w - 1));
      const T* a = r0 + ix * C;
      const T* b = r1 + ix * C;
      if constexpr (std::is_same_v<T, std::uint8_t> && C == 3) {
        MixRowBgr(a, b, o, x0 * C, x1 * C, w00, w01, w10, w11);
      } else if constexpr (std::is_same_v<T, std::uint16_t> && C == 1) {
        MixRowCounts(a, b, o, x0 * C, x1 * C, w00, w01, w10, w11);
      } else {
        MixRow<T, C>(a, b, o, x0 * C, x1 * C, w00, w01, w10, w11);
      }
      for (int x = x1; x < w; ++x)
        mix(x, std::clamp(x + ix, 0, w - 1), std::clamp(x + ix + 1, 0, w - 1));
    }
    return out;
  }

  RenderedImages Render(const RenderState& s) const {
    // The stream, this frame's only new geometry.
    const geometry::TriangleMesh stream_mesh = Tubes(s.stream);
    std::optional<raycast::Scene> stream;
    if (!stream_mesh.empty()) {
      stream.emplace();
      stream->AddMesh(stream_mesh);
      stream->Commit();
    }
    const raycast::Scene* stream_scene = stream ? &*stream : nullptr;

    std::mt19937_64 rng(seed ^
                        (0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(s.frame_index + 1)));
    std::normal_distribution<double> jitter(0.0, config.rig.camera_jitter_px);
    const double dx = jitter(rng), dy = jitter(rng);
    const double thermal_dx = jitter(rng), thermal_dy = jitter(rng);
    // The two cameras share nothing that changes: each renders on its own core. A colour-only
    // rig renders no thermal image (the jitter above is drawn all the same, so its RGB and depth
    // images are those of the same world with a thermal camera).
    RenderedImages out;
    cv::parallel_for_(cv::Range(0, config.rig.has_thermal ? 2 : 1), [&](const cv::Range& range) {
      for (int camera = range.start; camera < range.end; ++camera) {
        if (camera == 0) {
          RenderRgb(s, stream_scene, stream_mesh, &out);
          out.rgb = Shift(out.rgb, dx, dy, cv::INTER_LINEAR);
          out.depth_mm = Shift(out.depth_mm, dx, dy, cv::INTER_NEAREST);
          out.truth_mask = Shift(out.truth_mask, dx, dy, cv::INTER_NEAREST);
        } else {
          out.thermal = Shift(RenderThermal(s, stream_scene, stream_mesh), thermal_dx, thermal_dy,
                              cv::INTER_LINEAR);
        }
      }
    });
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

  // Noise-free 8-bit BGR, 16-bit depth and the truth mask. The static world's images are made
  // once; a frame redraws only the pixels that see liquid or something that moves.
  void RenderRgb(const RenderState& s, const raycast::Scene* stream_scene,
                 const geometry::TriangleMesh& stream_mesh, RenderedImages* out) const {
    const CameraCache& c = rgb;
    Scratch& w = rgb_scratch;
    // Undo the last frame's changes to the working colour and distances.
    for (int i : w.touched) {
      w.colour[i] = c.static_colour.at<cv::Vec3f>(i);
      w.visible_t[i] = c.t[i];
    }
    w.touched.clear();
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
      cv::Vec3f& px = w.colour[i];
      for (int k = 0; k < 3; ++k)
        px[k] = tint_dark * tint[k] * below[k] + 0.03f + spec;
      w.visible_t[i] = t;
      w.touched.push_back(i);
      mask.at<std::uint8_t>(i) = 255;
    }

    // Depth: what the structured light sees (water is invisible to it).
    out->depth_mm = c.static_depth_mm.clone();
    const Moving& source_hits = SourceHits(c, s, w);
    ForEach(c, source_hits, [&](int i, const raycast::Hit& h) {
      if (h.t < c.t[i]) out->depth_mm.at<std::uint16_t>(i) = DepthMm(c, i, h.t, h.normal);
      if (!(h.t < w.visible_t[i])) return;
      const Eigen::Vector3f c3 = sample.source_colour.cast<float>() * Lambert(h.normal);
      w.colour[i] = cv::Vec3f(c3.x(), c3.y(), c3.z());
      w.visible_t[i] = h.t;
      w.touched.push_back(i);
      mask.at<std::uint8_t>(i) = 0;
    });
    const Moving stream_hits = TraceStream(c, stream_scene, stream_mesh);
    ForEach(c, stream_hits, [&](int i, const raycast::Hit& h) {
      if (!(h.t < w.visible_t[i])) return;
      const Eigen::Vector3f half = (light - c.dir[i]).normalized();
      const float spec = float(config.appearance.specular * sample.light_intensity) *
                         std::pow(std::max(0.0f, h.normal.dot(half)), 30.0f);
      const float lit = Lambert(h.normal) * 0.8f;
      cv::Vec3f& px = w.colour[i];
      for (int k = 0; k < 3; ++k)
        px[k] = 0.55f * px[k] + 0.45f * tint[k] * lit + spec;
      w.visible_t[i] = h.t;
      w.touched.push_back(i);
      mask.at<std::uint8_t>(i) = 255;
    });

    // 8-bit sRGB BGR.
    out->rgb = c.static_rgb.clone();
    for (int i : w.touched) {
      const cv::Vec3f& px = w.colour[i];
      out->rgb.at<cv::Vec3b>(i) = cv::Vec3b(gamma(px[2]), gamma(px[1]), gamma(px[0]));
    }
    out->truth_mask = mask;
  }

  template <typename F>
  static void ForEach(const CameraCache& c, const Moving& m, F&& f) {
    for (int v = 0; v < m.box.height; ++v) {
      for (int u = 0; u < m.box.width; ++u) {
        const raycast::Hit& h = m.hits[static_cast<std::size_t>(v) * m.box.width + u];
        if (h.hit()) f((m.box.y + v) * c.width + m.box.x + u, h);
      }
    }
  }

  // Millimetres along +Z for a hit at distance t with normal n; 0 at grazing angles, which
  // structured light does not return.
  static std::uint16_t DepthMm(const CameraCache& c, int i, float t, const Eigen::Vector3f& n) {
    if (!(std::abs(n.dot(c.dir[i])) > 0.1f)) return 0;
    const float mm = std::clamp(t * c.z_per_t[i] * 1000.0f, 0.0f, 65535.0f);
    return static_cast<std::uint16_t>(mm + 0.5f);
  }

  cv::Mat RenderThermal(const RenderState& s, const raycast::Scene* stream_scene,
                        const geometry::TriangleMesh& stream_mesh) const {
    const CameraCache& c = thermal;
    const auto& th = config.thermal;
    const float room = float(th.room_temperature_c);
    Scratch& w = thermal_scratch;
    for (int i : w.touched)
      w.visible_t[i] = c.t[i];
    w.touched.clear();
    if (!w.dirty.empty()) {
      cv::Mat dirty = w.temperature(w.dirty);
      c.static_temperature(w.dirty).copyTo(dirty);
    }
    cv::Mat& temperature = w.temperature;
    const float liquid = float(s.target_temperature_c);
    const float fill = float(std::clamp(s.target_ml / target.cavity().capacity_ml(), 0.0, 1.0));
    for (int i : c.outer)
      temperature.at<float>(i) = room + float(th.outer_wall_fraction) * fill * (liquid - room);
    const float base_z = float(X_WR.translation().z());
    for (int i : c.inner) {
      float t = 0.0f;
      if (SeesLiquid(c, i, s, &t)) {
        temperature.at<float>(i) = liquid;
        w.visible_t[i] = t;
        w.touched.push_back(i);
      } else {
        const float z_R = c.origin.z() + c.t[i] * c.dir[i].z() - base_z;
        temperature.at<float>(i) = z_R < float(s.wetted_height_m)
                                       ? room + float(th.wetted_wall_fraction) * (liquid - room)
                                       : room + 0.3f;
      }
    }
    const float source_wall =
        room + float(th.source_wall_fraction) * (float(s.source_temperature_c) - room);
    const Moving& source_hits = SourceHits(c, s, w);
    ForEach(c, source_hits, [&](int i, const raycast::Hit& h) {
      if (!(h.t < w.visible_t[i])) return;
      temperature.at<float>(i) = source_wall;
      w.visible_t[i] = h.t;
      w.touched.push_back(i);
    });
    const float stream_temperature = float(s.source_temperature_c) - 1.0f;
    const Moving stream_hits = TraceStream(c, stream_scene, stream_mesh);
    ForEach(c, stream_hits, [&](int i, const raycast::Hit& h) {
      if (h.t < w.visible_t[i]) temperature.at<float>(i) = stream_temperature;
    });
    // The lens blur: the static world's is made once; only the pixels within the kernel's reach of
    // a change are blurred again (a blur of a region reads the pixels around it, so the values
    // are those of a blur of the whole image).
    const cv::Rect image(0, 0, c.width, c.height);
    w.dirty = (c.target_box | source_hits.box | stream_hits.box) & image;
    const int reach = 1 + static_cast<int>(std::ceil(4.0 * sample.thermal_blur_px));
    const cv::Rect changed = cv::Rect(w.dirty.x - reach, w.dirty.y - reach,
                                      w.dirty.width + 2 * reach, w.dirty.height + 2 * reach) &
                             image;
    cv::Mat raw = c.static_raw.clone();
    if (!w.dirty.empty()) {
      cv::Mat region;
      cv::GaussianBlur(temperature(changed), region, cv::Size(0, 0), sample.thermal_blur_px);
      cv::Mat raw_region = raw(changed);
      region.convertTo(raw_region, CV_16UC1, 1.0 / kThermalKelvinPerCount,
                       273.15 / kThermalKelvinPerCount);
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
