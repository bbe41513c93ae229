#include "decant/calibration/thermal_to_rgb.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <type_traits>

#include <yaml-cpp/yaml.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/sensors/image_file.h"

namespace decant::calibration {
namespace fs = std::filesystem;

namespace {

cv::Point2d Apply(const cv::Matx33d& H, const cv::Point2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

double Rms(const cv::Matx33d& H, const std::vector<cv::Point2f>& from,
           const std::vector<cv::Point2f>& to) {
  if (from.empty()) return -1.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const cv::Point2d d = Apply(H, from[i]) - cv::Point2d(to[i]);
    sum += d.dot(d);
  }
  return std::sqrt(sum / from.size());
}

// Reads typed fields from a calibration's YAML nodes; a field that is there but of the wrong kind
// is an InputError naming the file and the field, a field that is missing takes its default.
struct YamlFields {
  std::string where;

  template <typename T>
  T As(const YAML::Node& node, const std::string& field) const {
    if (!node || !node.IsScalar())
      throw InputError(where + ": field '" + field + "': expected a value");
    if constexpr (std::is_floating_point_v<T>) {
      // OpenCV writes a NaN as ".Nan", which YAML's own spellings (.nan, .NaN, .NAN) miss.
      if (node.Scalar() == ".Nan") return std::numeric_limits<T>::quiet_NaN();
    }
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(where + ": field '" + field + "': '" + node.Scalar() + "' is not a " +
                       (std::is_same_v<T, std::string> ? "string"
                        : std::is_integral_v<T>        ? "whole number"
                                                       : "number"));
    }
  }

  template <typename T>
  T Get(const YAML::Node& map, const char* field, T fallback) const {
    const YAML::Node node = map[field];
    if (!node || node.IsNull()) return fallback;
    return As<T>(node, field);
  }

  // A cv::Size as OpenCV writes it: [width, height].
  cv::Size Size(const YAML::Node& map, const char* field) const {
    const YAML::Node node = map[field];
    if (!node || !node.IsSequence() || node.size() != 2)
      throw InputError(where + ": field '" + field + "': missing or not [width, height]");
    const cv::Size size(As<int>(node[0], field), As<int>(node[1], field));
    if (size.width <= 0 || size.height <= 0 || size.width > 100000 || size.height > 100000)
      throw InputError(where + ": field '" + field + "': expected a size within 1..100000 px");
    return size;
  }
};

// Fits thermal -> RGB robustly: RANSAC for the inliers, then least squares on them.
cv::Matx33d Fit(MappingModel model, const std::vector<cv::Point2f>& thermal,
                const std::vector<cv::Point2f>& rgb, double threshold,
                std::vector<uchar>* inliers) {
  cv::Matx33d H = cv::Matx33d::eye();
  if (model == MappingModel::kAffine) {
    cv::Mat A = cv::estimateAffine2D(thermal, rgb, *inliers, cv::RANSAC, threshold, 4000, 0.999, 0);
    if (A.empty()) return H;
    std::vector<cv::Point2f> t_in, r_in;
    for (std::size_t i = 0; i < inliers->size(); ++i) {
      if ((*inliers)[i]) {
        t_in.push_back(thermal[i]);
        r_in.push_back(rgb[i]);
      }
    }
    // Least squares on the inliers: the normal equations of x' = A [x y 1].
    cv::Mat M(static_cast<int>(t_in.size()), 3, CV_64F),
        bx(static_cast<int>(t_in.size()), 1, CV_64F), by(static_cast<int>(t_in.size()), 1, CV_64F);
    for (int i = 0; i < M.rows; ++i) {
      M.at<double>(i, 0) = t_in[i].x;
      M.at<double>(i, 1) = t_in[i].y;
      M.at<double>(i, 2) = 1.0;
      bx.at<double>(i) = r_in[i].x;
      by.at<double>(i) = r_in[i].y;
    }
    cv::Mat ax, ay;
    cv::solve(M, bx, ax, cv::DECOMP_SVD);
    cv::solve(M, by, ay, cv::DECOMP_SVD);
    H = cv::Matx33d(ax.at<double>(0), ax.at<double>(1), ax.at<double>(2), ay.at<double>(0),
                    ay.at<double>(1), ay.at<double>(2), 0, 0, 1);
  } else {
    cv::Mat mask;
    cv::Mat h = cv::findHomography(thermal, rgb, cv::RANSAC, threshold, mask, 4000, 0.999);
    if (h.empty()) return H;
    inliers->assign(mask.begin<uchar>(), mask.end<uchar>());
    std::vector<cv::Point2f> t_in, r_in;
    for (std::size_t i = 0; i < inliers->size(); ++i) {
      if ((*inliers)[i]) {
        t_in.push_back(thermal[i]);
        r_in.push_back(rgb[i]);
      }
    }
    cv::Mat refined = cv::findHomography(t_in, r_in, 0);
    if (!refined.empty()) h = refined;
    H = cv::Matx33d(h);
    H *= 1.0 / H(2, 2);
  }
  return H;
}

// Fits the model to the views still in use, rejecting views that fit badly, until stable.
void Solve(ThermalCalibration* cal, const ThermalCalibrationOptions& o) {
  for (int round = 0; round < 5; ++round) {
    std::vector<cv::Point2f> thermal, rgb;
    for (const auto& v : cal->views) {
      if (!v.used) continue;
      thermal.insert(thermal.end(), v.thermal_corners.begin(), v.thermal_corners.end());
      rgb.insert(rgb.end(), v.rgb_corners.begin(), v.rgb_corners.end());
    }
    if (cal->views_used() < o.min_views || thermal.size() < 4) {
      std::string reasons;
      for (const auto& v : cal->views) {
        if (!v.used) reasons += "\n  " + v.name + ": " + v.reason;
      }
      throw InputError("thermal calibration: " + std::to_string(cal->views_used()) +
                       " usable view(s); need " + std::to_string(o.min_views) + reasons);
    }
    std::vector<uchar> inliers;
    cal->thermal_to_rgb = Fit(o.model, thermal, rgb, o.ransac_threshold_px, &inliers);
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < thermal.size(); ++i) {
      if (!inliers.empty() && !inliers[i]) continue;
      const cv::Point2d d = Apply(cal->thermal_to_rgb, thermal[i]) - cv::Point2d(rgb[i]);
      sum += d.dot(d);
      ++n;
    }
    cal->rms_px = n > 0 ? std::sqrt(sum / n) : 0.0;
    std::vector<double> rms;
    for (auto& v : cal->views) {
      if (!v.thermal_corners.empty())
        v.rms_px = Rms(cal->thermal_to_rgb, v.thermal_corners, v.rgb_corners);
      if (v.used) rms.push_back(v.rms_px);
    }
    std::sort(rms.begin(), rms.end());
    const double median = rms[rms.size() / 2];
    const double limit = std::min(o.max_view_rms_px, std::max(o.outlier_factor * median, 0.5));
    bool changed = false;
    for (auto& v : cal->views) {
      if (v.used && v.rms_px > limit) {
        v.used = false;
        char buf[160];
        std::snprintf(
            buf, sizeof buf,
            "outlying residual %.2f px (limit %.2f px: %.1f x the median %.2f px, at most %.2f)",
            v.rms_px, limit, o.outlier_factor, median, o.max_view_rms_px);
        v.reason = buf;
        changed = true;
      }
    }
    if (!changed) return;
  }
}

}  // namespace

MappingModel ParseMappingModel(const std::string& text) {
  if (text == "affine") return MappingModel::kAffine;
  if (text == "homography") return MappingModel::kHomography;
  throw InputError("model '" + text + "': expected 'affine' or 'homography'");
}

std::string ToString(MappingModel model) {
  return model == MappingModel::kAffine ? "affine" : "homography";
}

void ThermalCalibrationOptions::Validate() const {
  board.Validate();
  if (!(ransac_threshold_px > 0.0 && ransac_threshold_px <= 20.0)) {
    throw InputError("ransac_threshold_px = " + std::to_string(ransac_threshold_px) +
                     ": expected (0, 20]");
  }
  if (!(max_view_rms_px > 0.0 && max_view_rms_px <= 50.0)) {
    throw InputError("max_view_rms_px = " + std::to_string(max_view_rms_px) + ": expected (0, 50]");
  }
  if (!(outlier_factor >= 1.0))
    throw InputError("outlier_factor = " + std::to_string(outlier_factor) + ": expected >= 1");
  if (min_views < 1 || min_views > 1000)
    throw InputError("min_views = " + std::to_string(min_views) + ": expected 1..1000");
}

std::vector<ImagePair> LoadImagePairs(const fs::path& dir) {
  for (const char* sub : {"rgb", "thermal"}) {
    if (!fs::is_directory(dir / sub)) {
      throw InputError("calibration pairs '" + dir.string() + "': no " + sub +
                       "/ folder (expected rgb/ and thermal/)");
    }
  }
  std::map<std::string, fs::path> thermal;
  for (const auto& e : fs::directory_iterator(dir / "thermal")) {
    const auto ext = e.path().extension().string();
    if (ext == ".png" || ext == ".jpg" || ext == ".tif" || ext == ".tiff")
      thermal[e.path().stem().string()] = e.path();
  }
  std::vector<ImagePair> pairs;
  std::vector<fs::path> rgb;
  for (const auto& e : fs::directory_iterator(dir / "rgb"))
    rgb.push_back(e.path());
  std::sort(rgb.begin(), rgb.end());
  for (const auto& path : rgb) {
    auto it = thermal.find(path.stem().string());
    if (it == thermal.end()) continue;
    ImagePair p;
    p.name = path.stem().string();
    p.rgb = sensors::ReadImage(path, cv::IMREAD_COLOR, "RGB view");
    p.thermal = sensors::ReadImage(it->second, cv::IMREAD_UNCHANGED, "thermal view");
    pairs.push_back(std::move(p));
  }
  if (pairs.empty())
    throw InputError("calibration pairs '" + dir.string() + "': no rgb/NAME with a thermal/NAME");
  return pairs;
}

int ThermalCalibration::views_used() const {
  return static_cast<int>(
      std::count_if(views.begin(), views.end(), [](const ViewReport& v) { return v.used; }));
}

int ThermalCalibration::views_rejected() const {
  return static_cast<int>(views.size()) - views_used();
}

void ThermalCalibration::RecomputeResiduals() {
  for (auto& v : views)
    v.rms_px = Rms(thermal_to_rgb, v.thermal_corners, v.rgb_corners);
}

cv::Point2d ThermalCalibration::ThermalToRgb(const cv::Point2d& p) const {
  return Apply(thermal_to_rgb, p);
}
cv::Point2d ThermalCalibration::RgbToThermal(const cv::Point2d& p) const {
  return Apply(thermal_to_rgb.inv(), p);
}

ThermalCalibration DetectBoards(const std::vector<ImagePair>& pairs,
                                const ThermalCalibrationOptions& o,
                                const std::function<void(int, int)>& progress) {
  o.Validate();
  if (pairs.empty()) throw InputError("thermal calibration: no image pairs");
  ThermalCalibration cal;
  cal.model = o.model;
  cal.rgb_size = pairs.front().rgb.size();
  cal.thermal_size = pairs.front().thermal.size();
  const int total = static_cast<int>(pairs.size());
  for (const auto& pair : pairs) {
    if (progress) progress(static_cast<int>(cal.views.size()), total);
    ViewReport v;
    v.name = pair.name;
    if (pair.rgb.size() != cal.rgb_size || pair.thermal.size() != cal.thermal_size) {
      v.reason = "image sizes differ from the first pair's";
      cal.views.push_back(std::move(v));
      continue;
    }
    const BoardDetection rgb = FindBoard(pair.rgb, o.board);
    const BoardDetection thermal = FindBoard(pair.thermal, o.board);
    v.rgb_found = rgb.found;
    v.thermal_found = thermal.found;
    v.thermal_method = thermal.method;
    if (!rgb.found || !thermal.found) {
      v.reason = !rgb.found ? "RGB: " + rgb.reason : "thermal: " + thermal.reason;
      // What was found is kept for display; a view is fitted only with both.
      if (rgb.found) v.rgb_corners = rgb.corners;
      if (thermal.found) v.thermal_detected = thermal.corners;
      cal.views.push_back(std::move(v));
      continue;
    }
    // Finders may start at either end of the board. The cameras are mounted the same way up,
    // so the board runs the same way in both images: reverse the thermal order if it does not.
    const cv::Point2f d_rgb = rgb.corners.back() - rgb.corners.front();
    const cv::Point2f d_thermal = thermal.corners.back() - thermal.corners.front();
    v.rgb_corners = rgb.corners;
    v.thermal_corners = thermal.corners;
    if (d_rgb.dot(d_thermal) < 0.0f)
      std::reverse(v.thermal_corners.begin(), v.thermal_corners.end());
    v.thermal_detected = v.thermal_corners;
    v.used = true;
    cal.views.push_back(std::move(v));
  }
  if (progress) progress(total, total);
  return cal;
}

ThermalCalibration CalibrateThermalToRgb(const std::vector<ImagePair>& pairs,
                                         const ThermalCalibrationOptions& o) {
  ThermalCalibration cal = DetectBoards(pairs, o);
  Solve(&cal, o);
  return cal;
}

ThermalCalibration Resolve(const ThermalCalibration& previous,
                           const std::vector<std::string>& excluded,
                           const ThermalCalibrationOptions& o) {
  o.Validate();
  ThermalCalibration cal = previous;
  cal.model = o.model;
  for (auto& v : cal.views) {
    const bool out = std::find(excluded.begin(), excluded.end(), v.name) != excluded.end();
    if (!v.thermal_corners.empty() && !v.rgb_corners.empty()) {
      v.used = !out;
      v.reason = out ? "excluded by the user" : "";
    }
  }
  Solve(&cal, o);
  return cal;
}

void ThermalCalibration::Save(const fs::path& path) const {
  const fs::path tmp =
      path.parent_path() / (path.stem().string() + ".partial" + path.extension().string());
  {
    cv::FileStorage out(tmp.string(), cv::FileStorage::WRITE);
    if (!out.isOpened()) throw InputError("cannot write '" + path.string() + "'");
    out << "description"
        << "Decant thermal-to-RGB calibration: thermal pixel -> RGB pixel";
    out << "model" << ToString(model);
    out << "thermal_to_rgb" << cv::Mat(thermal_to_rgb);
    out << "rgb_size" << rgb_size;
    out << "thermal_size" << thermal_size;
    out << "rms_px" << rms_px;
    out << "views_used" << views_used();
    out << "views_rejected" << views_rejected();
    out << "views"
        << "[";
    for (const auto& v : views) {
      out << "{"
          << "name" << v.name << "used" << static_cast<int>(v.used) << "rms_px" << v.rms_px
          << "reason" << v.reason << "}";
    }
    out << "]";
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw InputError("cannot write '" + path.string() + "': " + ec.message());
}

ThermalCalibration ThermalCalibration::Load(const fs::path& path) {
  const std::string where = "calibration '" + path.string() + "'";
  if (!fs::exists(path)) throw InputError(where + ": no such file");
  if (!fs::is_regular_file(path)) throw InputError(where + ": not a file");
  // A calibration is a few hundred bytes per view; the parser holds a file whole.
  if (fs::file_size(path) > (16u << 20))
    throw InputError(where + ": larger than 16 MB; expected a calibration YAML");
  // OpenCV writes the file, but yaml-cpp reads it: OpenCV 4.6's YAML parser loops for ever on
  // some mangled files (four found by fuzz_calibration_yaml, tests/data/fuzz/README.md),
  // and a loop cannot be caught. OpenCV's "%YAML:1.0" is an unknown directive to yaml-cpp, which
  // skips it; its "!!opencv-matrix" tag is only a tag.
  YAML::Node loaded;
  try {
    loaded = YAML::LoadFile(path.string());
  } catch (const std::exception& e) {
    // YAML::ParserException (with the line and column), or BadFile.
    throw InputError(where + ": not a readable YAML file: " + e.what());
  }
  // Looked up through a const node: a missing key is then an invalid node, not a new entry.
  const YAML::Node& root = loaded;
  if (!root.IsMap()) throw InputError(where + ": expected a YAML mapping of calibration fields");
  ThermalCalibration cal;
  const YamlFields fields{where};
  const std::string model = fields.Get<std::string>(root, "model", "");
  if (model.empty()) throw InputError(where + ": field 'model': missing");
  try {
    cal.model = ParseMappingModel(model);
  } catch (const InputError& e) {
    throw InputError(where + ": field 'model': " + e.what());
  }
  const YAML::Node matrix = root["thermal_to_rgb"];
  const bool is_map = matrix && matrix.IsMap();
  const YAML::Node data = is_map ? matrix["data"] : YAML::Node();
  if (!is_map || fields.Get<int>(matrix, "rows", 0) != 3 ||
      fields.Get<int>(matrix, "cols", 0) != 3 || !data || !data.IsSequence() || data.size() != 9) {
    throw InputError(where + ": field 'thermal_to_rgb': expected a 3x3 matrix of doubles");
  }
  for (int i = 0; i < 9; ++i) {
    cal.thermal_to_rgb.val[i] = fields.As<double>(data[i], "thermal_to_rgb");
    if (!std::isfinite(cal.thermal_to_rgb.val[i]))
      throw InputError(where + ": field 'thermal_to_rgb': not finite");
  }
  if (std::abs(cv::determinant(cal.thermal_to_rgb)) < 1e-12)
    throw InputError(where + ": field 'thermal_to_rgb': singular");
  cal.rgb_size = fields.Size(root, "rgb_size");
  cal.thermal_size = fields.Size(root, "thermal_size");
  cal.rms_px = fields.Get<double>(root, "rms_px", cal.rms_px);
  const YAML::Node views = root["views"];
  const bool no_views = !views || views.IsNull();
  if (!no_views && !views.IsSequence())
    throw InputError(where + ": field 'views': expected a list");
  for (const YAML::Node& node : no_views ? YAML::Node() : views) {
    if (!node.IsMap()) throw InputError(where + ": field 'views': expected a list of mappings");
    ViewReport v;
    v.name = fields.Get<std::string>(node, "name", "");
    // What Save writes always has a name; a view without one is a file read wrongly (a flow map
    // written "{ name:x }", whose keys then run on into their values).
    if (v.name.empty()) throw InputError(where + ": field 'views': a view without a name");
    v.used = fields.Get<int>(node, "used", 0) != 0;
    v.rms_px = fields.Get<double>(node, "rms_px", v.rms_px);
    v.reason = fields.Get<std::string>(node, "reason", "");
    cal.views.push_back(std::move(v));
  }
  return cal;
}

namespace {

// The mapping as the warps read it: an affine model's first two rows alone (warpAffine ignores the
// third), a homography up to its scale, signed so that the middle of the RGB image is in front
// (warpPerspective divides by any sign).
cv::Matx33d ThermalToRgbAsWarped(const ThermalCalibration& c) {
  cv::Matx33d H = c.thermal_to_rgb;
  if (c.model == MappingModel::kAffine) {
    H(2, 0) = 0.0;
    H(2, 1) = 0.0;
    H(2, 2) = 1.0;
    return H;
  }
  const cv::Vec3d middle =
      H.inv() * cv::Vec3d(c.rgb_size.width / 2.0, c.rgb_size.height / 2.0, 1.0);
  return middle[2] < 0.0 ? cv::Matx33d(-1.0 * H) : H;
}

}  // namespace

Registration::Registration(const ThermalCalibration& calibration)
    : calibration_(calibration), thermal_to_rgb_(ThermalToRgbAsWarped(calibration)) {
  const cv::Size size = calibration_.rgb_size;
  if (size.width <= 0 || size.height <= 0) return;
  const cv::Matx33d rgb_to_thermal = thermal_to_rgb_.inv();
  cv::Mat map_x(size, CV_32FC1), map_y(size, CV_32FC1);
  // Far outside any thermal image: reads only the border (0).
  constexpr float kNowhere = -1000.0f;
  for (int v = 0; v < size.height; ++v) {
    float* x = map_x.ptr<float>(v);
    float* y = map_y.ptr<float>(v);
    for (int u = 0; u < size.width; ++u) {
      const cv::Vec3d q = rgb_to_thermal * cv::Vec3d(u, v, 1.0);
      const bool seen = q[2] > 0.0 && std::isfinite(q[0] / q[2]) && std::isfinite(q[1] / q[2]) &&
                        std::abs(q[0] / q[2]) < 30000.0 && std::abs(q[1] / q[2]) < 30000.0;
      x[u] = seen ? static_cast<float>(q[0] / q[2]) : kNowhere;
      y[u] = seen ? static_cast<float>(q[1] / q[2]) : kNowhere;
    }
  }
  cv::convertMaps(map_x, map_y, map_xy_, map_a_, CV_16SC2);
}

cv::Mat Registration::WarpToRgb(const cv::Mat& thermal_image, int interpolation,
                                const cv::Rect& rgb_box) const {
  const cv::Rect all({0, 0}, calibration_.rgb_size);
  const cv::Rect box = rgb_box.empty() ? all : rgb_box & all;
  cv::Mat out;
  if (box.empty()) return cv::Mat(0, 0, thermal_image.type());
  if (interpolation == cv::INTER_LINEAR && !map_xy_.empty()) {
    cv::remap(thermal_image, out, map_xy_(box), map_a_(box), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar(0));
    return out;
  }
  // The box's own pixels: RGB pixels shifted by its corner.
  const cv::Matx33d H =
      cv::Matx33d(1, 0, -box.x, 0, 1, -box.y, 0, 0, 1) * calibration_.thermal_to_rgb;
  if (calibration_.model == MappingModel::kAffine) {
    const cv::Matx23d A(H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2));
    cv::warpAffine(thermal_image, out, A, box.size(), interpolation, cv::BORDER_CONSTANT,
                   cv::Scalar(0));
  } else {
    cv::warpPerspective(thermal_image, out, H, box.size(), interpolation, cv::BORDER_CONSTANT,
                        cv::Scalar(0));
  }
  return out;
}

cv::Rect Registration::RgbBoxReading(const cv::Rect& thermal_box) const {
  const cv::Rect all({0, 0}, calibration_.rgb_size);
  if (thermal_box.empty()) return {};
  // An RGB pixel reads the thermal pixels at and right of and below where it lands, to 1/32 of a
  // pixel: it reads the box only if it lands within a pixel and a half of it. That rectangle maps
  // onto the convex hull of its corners' images where the mapping keeps them all in front.
  const double x0 = thermal_box.x - 1.5, x1 = thermal_box.x + thermal_box.width + 0.5;
  const double y0 = thermal_box.y - 1.5, y1 = thermal_box.y + thermal_box.height + 0.5;
  double u_min = INFINITY, u_max = -INFINITY, v_min = INFINITY, v_max = -INFINITY;
  for (const cv::Vec3d& corner :
       {cv::Vec3d(x0, y0, 1), cv::Vec3d(x1, y0, 1), cv::Vec3d(x0, y1, 1), cv::Vec3d(x1, y1, 1)}) {
    const cv::Vec3d q = thermal_to_rgb_ * corner;
    if (!(q[2] > 0.0) || !std::isfinite(q[0] / q[2]) || !std::isfinite(q[1] / q[2])) return all;
    u_min = std::min(u_min, q[0] / q[2]);
    u_max = std::max(u_max, q[0] / q[2]);
    v_min = std::min(v_min, q[1] / q[2]);
    v_max = std::max(v_max, q[1] / q[2]);
  }
  const auto clamp = [](double x) { return std::clamp(x, -1e6, 1e6); };
  const int u0 = static_cast<int>(std::floor(clamp(u_min))) - 1;
  const int v0 = static_cast<int>(std::floor(clamp(v_min))) - 1;
  const int u1 = static_cast<int>(std::ceil(clamp(u_max))) + 1;
  const int v1 = static_cast<int>(std::ceil(clamp(v_max))) + 1;
  return cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1) & all;
}

}  // namespace decant::calibration
