#include "decant/calibration/intrinsics.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/sensors/image_file.h"

namespace decant::calibration {
namespace fs = std::filesystem;

std::vector<NamedImage> LoadImages(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError("images '" + dir.string() + "': not a directory");
  std::vector<fs::path> paths;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff")
      paths.push_back(e.path());
  }
  std::sort(paths.begin(), paths.end());
  if (paths.empty()) throw InputError("images '" + dir.string() + "': no PNG, JPEG or TIFF images");
  std::vector<NamedImage> images;
  for (const auto& p : paths) {
    images.push_back({p.filename().string(), sensors::ReadImage(p, cv::IMREAD_UNCHANGED, "image")});
  }
  return images;
}

std::vector<IntrinsicsView> DetectIntrinsicsViews(const std::vector<NamedImage>& images,
                                                  const IntrinsicsOptions& o,
                                                  const std::function<void(int, int)>& progress) {
  o.board.Validate();
  std::vector<IntrinsicsView> views;
  const int total = static_cast<int>(images.size());
  for (const auto& img : images) {
    if (progress) progress(static_cast<int>(views.size()), total);
    views.push_back({img.name, img.image.size(), FindBoard(img.image, o.board, o.subpixel_window)});
  }
  if (progress) progress(total, total);
  return views;
}

IntrinsicsResult SolveIntrinsics(const std::vector<IntrinsicsView>& views,
                                 const std::vector<std::string>& excluded,
                                 const IntrinsicsOptions& o) {
  o.board.Validate();
  IntrinsicsResult r;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> points;
  for (const auto& view : views) {
    if (r.image_size.area() == 0) r.image_size = view.image_size;
    if (view.image_size != r.image_size) {
      r.rejected.emplace_back(view.name, "size differs from the first image's");
      continue;
    }
    if (!view.detection.found) {
      r.rejected.emplace_back(view.name, view.detection.reason);
      continue;
    }
    if (std::find(excluded.begin(), excluded.end(), view.name) != excluded.end()) {
      r.rejected.emplace_back(view.name, "excluded by the user");
      continue;
    }
    object.push_back(o.board.ObjectPoints());
    points.push_back(view.detection.corners);
    r.used.push_back(view.name);
  }
  if (static_cast<int>(r.used.size()) < o.min_views) {
    std::string reasons;
    for (const auto& [name, why] : r.rejected)
      reasons += "\n  " + name + ": " + why;
    throw InputError("intrinsics: the board was found in " + std::to_string(r.used.size()) +
                     " image(s); need " + std::to_string(o.min_views) + reasons);
  }
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat dist;
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (o.fix_aspect) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  cv::Mat std_intr, std_extr, per_view;
  r.rms_px = cv::calibrateCamera(object, points, r.image_size, K, dist, rvecs, tvecs, std_intr,
                                 std_extr, per_view, flags);
  r.K = cv::Matx33d(K);
  r.distortion = dist;
  for (int i = 0; i < per_view.rows; ++i)
    r.per_view_rms_px.push_back(per_view.at<double>(i));
  return r;
}

IntrinsicsResult CalibrateIntrinsics(const std::vector<NamedImage>& images,
                                     const IntrinsicsOptions& o) {
  return SolveIntrinsics(DetectIntrinsicsViews(images, o), {}, o);
}

void WriteCameraInfoYaml(const fs::path& path, const std::string& camera_name,
                         const IntrinsicsResult& r) {
  std::ostringstream y;
  y.precision(10);
  auto list = [&y](const double* v, int n) {
    y << "[";
    for (int i = 0; i < n; ++i)
      y << (i ? ", " : "") << v[i];
    y << "]";
  };
  y << "image_width: " << r.image_size.width << "\nimage_height: " << r.image_size.height
    << "\ncamera_name: " << camera_name << "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: ";
  list(r.K.val, 9);
  std::vector<double> d(5, 0.0);
  for (int i = 0; i < std::min<int>(5, static_cast<int>(r.distortion.total())); ++i)
    d[i] = r.distortion.at<double>(i);
  y << "\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: ";
  list(d.data(), 5);
  const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  y << "\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: ";
  list(identity, 9);
  const double P[12] = {r.K(0, 0), 0, r.K(0, 2), 0, 0, r.K(1, 1), r.K(1, 2), 0, 0, 0, 1, 0};
  y << "\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: ";
  list(P, 12);
  y << "\n";
  const fs::path tmp = path.string() + ".partial";
  {
    std::ofstream out(tmp);
    if (!out) throw InputError("cannot write '" + path.string() + "'");
    out << y.str();
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw InputError("cannot write '" + path.string() + "': " + ec.message());
}

}  // namespace decant::calibration
