// The paper's heated checkerboard: a paper pattern on a 61 x 61 cm aluminium sheet under a
// spotlight. In RGB the squares are black and white; in thermal the black squares, which absorb
// more of the light, are a few degrees warmer, seen blurred and noisy; the bare aluminium
// reflects the cooler room.
#include <cmath>
#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/dataset/sequence.h"
#include "decant/raycast/scene.h"
#include "decant/sensors/image_file.h"
#include "decant/sim/record.h"
#include "decant/sim/rig.h"

namespace decant::sim {
namespace {

namespace fs = std::filesystem;

geometry::TriangleMesh Quad(double half) {
  geometry::TriangleMesh m;
  m.vertices = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// What the board looks like at board coordinates (x, y) from its centre, metres: 0 black square,
// 1 white paper, 2 bare aluminium.
int BoardMaterial(const CalibrationSceneConfig& c, double x, double y) {
  const double w = c.board_cols * c.square_m, h = c.board_rows * c.square_m;
  const double paper = 0.03;
  if (std::abs(x) > 0.5 * w + paper || std::abs(y) > 0.5 * h + paper) return 2;
  if (std::abs(x) >= 0.5 * w || std::abs(y) >= 0.5 * h) return 1;
  const int i = static_cast<int>(std::floor((x + 0.5 * w) / c.square_m));
  const int j = static_cast<int>(std::floor((y + 0.5 * h) / c.square_m));
  return (i + j) % 2 == 0 ? 0 : 1;
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  sensors::WriteImage(path, image);
}

}  // namespace

void RenderCalibrationViews(const CalibrationOptions& options) {
  const SimConfig& config = options.config;
  config.Validate();
  if (options.views < 1 || options.views > 1000) {
    throw InputError("--views " + std::to_string(options.views) + ": expected 1..1000");
  }
  if (options.out.empty()) throw InputError("--out: an output directory is required");
  const auto& cal = config.calibration;
  std::mt19937_64 rng(options.seed ^ 0xCA1B0A4DULL);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);

  // The rig with its cameras; the containers do not matter here, so neutral definitions stand in.
  geometry::ContainerDefinition none;
  auto sample_rng = rng;
  SceneSample sample = SceneSample::Draw(config, none, none, sample_rng);
  sample.X_WR = Eigen::Isometry3d::Identity();
  const Rig rig(config, sample);
  const sensors::Camera& rgb = rig.rgb_camera();
  const sensors::Camera& thermal = rig.thermal_camera();

  fs::create_directories(options.out / "rgb");
  fs::create_directories(options.out / "thermal");
  const double room = config.thermal.room_temperature_c;

  for (int view = 0; view < options.views; ++view) {
    // Lying near the pour plane, around where the target stands, a little tilted and turned.
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() =
        Eigen::Vector3d(unit(rng) * cal.position_jitter_m, unit(rng) * cal.position_jitter_m,
                        cal.plane_height_m + 0.004 * unit(rng));
    const double tilt = cal.tilt_deg * M_PI / 180.0;
    X_WB.linear() = (Eigen::AngleAxisd(unit(rng) * 0.35, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(unit(rng) * tilt, Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(unit(rng) * tilt, Eigen::Vector3d::UnitY()))
                        .toRotationMatrix();
    raycast::Scene scene;
    scene.AddMesh(Quad(0.5 * cal.sheet_m), X_WB);
    scene.Commit();
    const Eigen::Isometry3d X_BW = X_WB.inverse();
    const double contrast = Uniform(rng, cal.heat_contrast_c);
    const double blur = Uniform(rng, cal.thermal_blur_px);
    const double board_c = room + 3.0 + 2.0 * unit(rng);
    std::normal_distribution<double> noise(0.0, 1.0);

    auto render = [&](const sensors::Camera& camera, bool is_thermal) {
      const auto& k = camera.intrinsics;
      cv::Mat image(k.height, k.width, is_thermal ? CV_32FC1 : CV_32FC3);
      std::vector<raycast::Ray> rays(static_cast<std::size_t>(k.width) * k.height);
      for (int v = 0; v < k.height; ++v) {
        for (int u = 0; u < k.width; ++u) {
          auto& r = rays[static_cast<std::size_t>(v) * k.width + u];
          r.origin = camera.Origin_W().cast<float>();
          r.direction = camera.RayDirection_W(u, v).cast<float>();
        }
      }
      std::vector<raycast::Hit> hits(rays.size());
      scene.CastBatch(rays, hits);
      for (std::size_t i = 0; i < rays.size(); ++i) {
        const Eigen::Vector3d p = (rays[i].origin + hits[i].t * rays[i].direction).cast<double>();
        const bool on_board = hits[i].hit();
        // Off the board: the table below (its plane z = 0).
        const double t_table = -rays[i].origin.z() / rays[i].direction.z();
        const Eigen::Vector3d q =
            (rays[i].origin + float(t_table) * rays[i].direction).cast<double>();
        if (is_thermal) {
          double c = room + 0.4 * std::sin(q.x() * 3.0) * std::cos(q.y() * 2.0);
          if (on_board) {
            const Eigen::Vector3d b = X_BW * p;
            const int m = BoardMaterial(cal, b.x(), b.y());
            const double spot =
                1.0 - 0.3 * (b.head<2>().squaredNorm() / (0.09 * cal.sheet_m * cal.sheet_m));
            c = m == 2 ? room - 2.0 : board_c + (m == 0 ? contrast * spot : 0.0);
          }
          image.at<float>(static_cast<int>(i)) = static_cast<float>(c);
        } else {
          const Eigen::Vector3d n =
              on_board ? Eigen::Vector3d(X_WB.linear().col(2)) : Eigen::Vector3d::UnitZ();
          const double lit = sample.ambient + sample.light_intensity *
                                                  std::max(0.0, n.dot(sample.light_direction_W));
          Eigen::Vector3d albedo = sample.table_colour;
          if (on_board) {
            const Eigen::Vector3d b = X_BW * p;
            const int m = BoardMaterial(cal, b.x(), b.y());
            albedo = m == 0   ? Eigen::Vector3d::Constant(0.04)
                     : m == 1 ? Eigen::Vector3d::Constant(0.85)
                              : Eigen::Vector3d(0.62, 0.63, 0.66);
          }
          const Eigen::Vector3d c = albedo * lit;
          image.at<cv::Vec3f>(static_cast<int>(i)) =
              cv::Vec3f(float(c.z()), float(c.y()), float(c.x()));
        }
      }
      if (is_thermal) {
        cv::GaussianBlur(image, image, cv::Size(0, 0), blur);
        cv::Mat raw(k.height, k.width, CV_16UC1);
        for (int i = 0; i < k.width * k.height; ++i) {
          const double kelvin = image.at<float>(i) + 0.3 * noise(rng) + 273.15;
          raw.at<std::uint16_t>(i) = static_cast<std::uint16_t>(std::lround(kelvin / 0.01));
        }
        return raw;
      }
      cv::Mat out(k.height, k.width, CV_8UC3);
      for (int i = 0; i < k.width * k.height; ++i) {
        const cv::Vec3f c = image.at<cv::Vec3f>(i);
        for (int ch = 0; ch < 3; ++ch) {
          const double linear = std::clamp(double(c[ch]) + 2.0 / 255.0 * noise(rng), 0.0, 1.0);
          out.at<cv::Vec3b>(i)[ch] =
              static_cast<uchar>(std::lround(255.0 * std::pow(linear, 1.0 / 2.2)));
        }
      }
      return out;
    };
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", view);
    WritePng(options.out / "rgb" / name, render(rgb, false));
    WritePng(options.out / "thermal" / name, render(thermal, true));
  }

  // The true thermal-to-RGB mapping for points on the plane the boards lie near: a homography,
  // fitted exactly to the projections of a grid of points on that plane.
  std::vector<cv::Point2f> in_thermal, in_rgb;
  for (double x = -0.2; x <= 0.2001; x += 0.05) {
    for (double y = -0.2; y <= 0.2001; y += 0.05) {
      const Eigen::Vector3d p(x, y, cal.plane_height_m);
      const Eigen::Vector2d a = thermal.Project(p), b = rgb.Project(p);
      in_thermal.emplace_back(float(a.x()), float(a.y()));
      in_rgb.emplace_back(float(b.x()), float(b.y()));
    }
  }
  const cv::Mat H = cv::findHomography(in_thermal, in_rgb, 0);
  // The table area: where targets stand, 15 cm around the origin, in RGB pixels.
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (double x : {-0.15, 0.15}) {
    for (double y : {-0.15, 0.15}) {
      const Eigen::Vector2d px = rgb.Project(Eigen::Vector3d(x, y, cal.plane_height_m));
      u0 = std::min(u0, px.x());
      v0 = std::min(v0, px.y());
      u1 = std::max(u1, px.x());
      v1 = std::max(v1, px.y());
    }
  }
  const cv::Rect table = cv::Rect(cv::Point(int(u0), int(v0)), cv::Point(int(u1), int(v1))) &
                         cv::Rect(0, 0, rgb.intrinsics.width, rgb.intrinsics.height);
  const fs::path yaml = options.out / "true_mapping.yaml";
  const fs::path tmp = options.out / "true_mapping.partial.yaml";
  {
    cv::FileStorage fsw(tmp.string(), cv::FileStorage::WRITE);
    fsw << "description"
        << "true thermal-to-RGB pixel mapping for points on the plane z_W = plane_height_m";
    fsw << "H_thermal_to_rgb" << H;
    fsw << "plane_height_m" << cal.plane_height_m;
    fsw << "table_area_rgb_px" << table;
    fsw << "views" << options.views;
    fsw << "board_inner_corners_cols" << cal.board_cols - 1;
    fsw << "board_inner_corners_rows" << cal.board_rows - 1;
    fsw << "square_m" << cal.square_m;
    fsw << "rgb_K" << cv::Mat(cv::Matx33d(rgb.intrinsics.K().data()).t());
    fsw << "thermal_K" << cv::Mat(cv::Matx33d(thermal.intrinsics.K().data()).t());
    fsw << "rgb_size" << cv::Size(rgb.intrinsics.width, rgb.intrinsics.height);
    fsw << "thermal_size" << cv::Size(thermal.intrinsics.width, thermal.intrinsics.height);
  }
  fs::rename(tmp, yaml);
}

}  // namespace decant::sim
