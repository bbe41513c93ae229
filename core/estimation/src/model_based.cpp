#include "decant/estimation/model_based.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/raycast/container_view.h"

namespace decant::estimation {

void ObservationTable::Validate() const {
  for (double p : {liquid_given_liquid, liquid_given_not, liquid_given_edge}) {
    if (!(p > 0.0 && p < 1.0))
      throw InputError("observation table: probability " + std::to_string(p) + ": expected (0, 1)");
  }
  if (edge_px < 0 || edge_px > 10)
    throw InputError("observation table: edge_px " + std::to_string(edge_px) +
                     ": expected 0..10 pixels");
}

nlohmann::json ObservationTable::ToJson() const {
  return {{"format", "decant-observation-table"},
          {"format_version", 1},
          {"liquid_given_liquid", liquid_given_liquid},
          {"liquid_given_not", liquid_given_not},
          {"edge_px", edge_px},
          {"liquid_given_edge", liquid_given_edge},
          {"provenance", provenance}};
}

ObservationTable ObservationTable::FromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object()) throw InputError(what + ": expected a JSON object");
  const JsonFields f(j, what);
  if (f.String("format", "") != "decant-observation-table")
    f.Fail("format", "\"decant-observation-table\"");
  if (f.Integer("format_version") != 1) f.Fail("format_version", "1");
  ObservationTable t;
  t.liquid_given_liquid = f.Number("liquid_given_liquid");
  t.liquid_given_not = f.Number("liquid_given_not");
  t.edge_px = f.Integer("edge_px", 0);
  t.liquid_given_edge = f.Number("liquid_given_edge", t.liquid_given_edge);
  t.provenance = f.String("provenance", "");
  try {
    t.Validate();
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
  return t;
}

void ObservationTable::Save(const std::filesystem::path& path) const {
  WriteJsonFile(path, ToJson());
}

ObservationTable ObservationTable::Load(const std::filesystem::path& path) {
  return FromJson(ReadJsonFile(path, "observation table"),
                  "observation table '" + path.string() + "'");
}

void LabelRates::Add(const LabelRates& o) {
  for (int c = 0; c < 3; ++c) {
    pixels[c] += o.pixels[c];
    labelled[c] += o.labelled[c];
  }
  frames += o.frames;
}

ObservationTable LabelRates::Table(int edge_px, const std::string& provenance) const {
  const char* names[] = {"not liquid", "edge", "liquid"};
  std::array<double, 3> rate{};
  for (int c = 0; c < 3; ++c) {
    if (c == 1 && edge_px == 0) continue;
    if (!(pixels[c] > 0.0))
      throw InputError("observation fit: no " + std::string(names[c]) +
                       " pixels were seen (no frames, or no liquid in any)");
    rate[c] = std::clamp(labelled[c] / pixels[c], 0.01, 0.99);
  }
  ObservationTable t;
  t.liquid_given_not = rate[0];
  t.liquid_given_liquid = rate[2];
  t.edge_px = edge_px;
  if (edge_px > 0) t.liquid_given_edge = rate[1];
  t.provenance = provenance;
  t.Validate();
  return t;
}

ModelBasedObserver::ModelBasedObserver(const geometry::Container& container,
                                       const Eigen::Isometry3d& X_WR, const sensors::Camera& rgb,
                                       const VolumeBins& bins, const ObservationTable& table,
                                       const LabelCamera* labelled_by)
    : bins_(bins), table_(table), size_(rgb.intrinsics.width, rgb.intrinsics.height) {
  bins.Validate();
  table.Validate();
  const geometry::Cavity& cavity = container.cavity();
  // Each bin's surface height in W: the fill-height table, by bisection once per pose.
  std::vector<double> volumes_ml(bins.count);
  for (int b = 0; b < bins.count; ++b)
    volumes_ml[b] = std::clamp(bins.centre_ml(b), 0.0, cavity.capacity_ml());
  const std::vector<double> heights = cavity.FillHeightTable(volumes_ml);
  std::vector<double> surface_z(bins.count);
  for (int b = 0; b < bins.count; ++b) {
    surface_z[b] =
        X_WR.translation().z() + (volumes_ml[b] <= 0.0 ? cavity.floor_height_m() : heights[b]);
  }
  auto looks_down_inside = [](const raycast::Ray& r, const raycast::Hit& solid,
                              const raycast::Hit& cavity_hit) {
    return raycast::LooksInside(r, solid, cavity_hit) && r.direction.z() < 0.0f;
  };
  // The first bin whose surface the ray meets between entering the cavity and meeting the mesh.
  auto first_bin = [&](const raycast::Ray& r, const raycast::Hit& solid,
                       const raycast::Hit& cavity_hit) {
    const double z_hit = r.origin.z() + solid.t * r.direction.z();
    const double z_enter = r.origin.z() + cavity_hit.t * r.direction.z();
    for (int b = 0; b < bins.count; ++b) {
      if (surface_z[b] >= z_hit && surface_z[b] <= z_enter + 1e-6) return b;
    }
    return bins.count;
  };
  const std::vector<raycast::Ray> rays = raycast::CameraRays(rgb);
  const raycast::ContainerHits hits = raycast::CastAtContainer(container, X_WR, rays);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (looks_down_inside(rays[i], hits.solid[i], hits.cavity[i]))
      pixel_.push_back(static_cast<int>(i));
  }
  if (labelled_by == nullptr) {
    for (int i : pixel_)
      first_bin_.push_back(first_bin(rays[i], hits.solid[i], hits.cavity[i]));
  } else {
    // Each inner pixel's label came from the labelling camera's ray through to_rgb^-1 of it; a
    // pixel that ray leaves the camera's image for, or that sees no inside, is never liquid.
    const sensors::Camera& camera = labelled_by->camera;
    // A homography is defined up to scale: take the sign that puts the image in front.
    cv::Matx33d from_rgb = labelled_by->to_rgb.inv();
    if ((from_rgb * cv::Vec3d(0.5 * size_.width, 0.5 * size_.height, 1.0))[2] < 0.0)
      from_rgb = -from_rgb;
    const Eigen::Vector3f origin = camera.Origin_W().cast<float>();
    std::vector<raycast::Ray> seen(pixel_.size());
    std::vector<bool> in_view(pixel_.size(), false);
    for (std::size_t j = 0; j < pixel_.size(); ++j) {
      const int u = pixel_[j] % size_.width, v = pixel_[j] / size_.width;
      const cv::Vec3d q = from_rgb * cv::Vec3d(u, v, 1.0);
      if (!(q[2] > 0.0)) continue;
      const double x = q[0] / q[2], y = q[1] / q[2];
      if (!(x >= -0.5 && y >= -0.5 && x < camera.intrinsics.width - 0.5 &&
            y < camera.intrinsics.height - 0.5))
        continue;
      seen[j].origin = origin;
      seen[j].direction = camera.RayDirection_W(x, y).cast<float>();
      in_view[j] = true;
    }
    const raycast::ContainerHits seen_hits = raycast::CastAtContainer(container, X_WR, seen);
    for (std::size_t j = 0; j < pixel_.size(); ++j) {
      const bool inside =
          in_view[j] && looks_down_inside(seen[j], seen_hits.solid[j], seen_hits.cavity[j]);
      first_bin_.push_back(inside ? first_bin(seen[j], seen_hits.solid[j], seen_hits.cavity[j])
                                  : bins.count);
    }
  }
  edge_bin_ = first_bin_;
  if (table.edge_px > 0) {
    // The first bin at which some pixel within edge_px is expected liquid: a minimum filter
    // (erosion) of the per-pixel threshold, over a disc.
    cv::Mat first(size_, CV_32FC1, cv::Scalar(static_cast<float>(bins.count)));
    for (std::size_t j = 0; j < pixel_.size(); ++j)
      first.at<float>(pixel_[j]) = static_cast<float>(first_bin_[j]);
    cv::Mat near;
    const int side = 2 * table.edge_px + 1;
    cv::erode(first, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {side, side}));
    for (std::size_t j = 0; j < pixel_.size(); ++j)
      edge_bin_[j] = std::min(first_bin_[j], static_cast<int>(near.at<float>(pixel_[j])));
  }
}

std::vector<double> ModelBasedObserver::LogLikelihood(const cv::Mat& labels) const {
  if (labels.size() != size_) {
    throw InputError("labels are " + std::to_string(labels.cols) + "x" +
                     std::to_string(labels.rows) + "; expected " + std::to_string(size_.width) +
                     "x" + std::to_string(size_.height));
  }
  const bool soft = labels.type() == CV_32FC1;
  if (!soft && labels.type() != CV_8UC1)
    throw InputError("labels: expected 8-bit or float single-channel");
  const double ll_liquid_obs_liquid = std::log(table_.liquid_given_liquid);
  const double ll_not_obs_liquid = std::log(1.0 - table_.liquid_given_liquid);
  const double ll_liquid_obs_not = std::log(table_.liquid_given_not);
  const double ll_not_obs_not = std::log(1.0 - table_.liquid_given_not);
  const double ll_liquid_obs_edge = std::log(table_.liquid_given_edge);
  const double ll_not_obs_edge = std::log(1.0 - table_.liquid_given_edge);
  // L(b) = sum_j N_j + sum over pixels at the edge at b of (E_j - N_j) + sum over pixels expected
  // liquid at b of (A_j - N_j): a pixel is not, then edge (from edge_bin_), then liquid (from
  // first_bin_) as the bins rise.
  std::vector<double> delta(bins_.count + 1, 0.0);
  double base = 0.0;
  for (std::size_t j = 0; j < pixel_.size(); ++j) {
    // log P(observation | expected liquid), ... | at the edge, ... | expected not.
    double a, e, n;
    if (soft) {
      const float p = labels.at<float>(pixel_[j]);
      if (!std::isfinite(p)) continue;
      const double q = std::clamp(static_cast<double>(p), 0.0, 1.0);
      a = std::log(q * table_.liquid_given_liquid + (1.0 - q) * (1.0 - table_.liquid_given_liquid));
      e = std::log(q * table_.liquid_given_edge + (1.0 - q) * (1.0 - table_.liquid_given_edge));
      n = std::log(q * table_.liquid_given_not + (1.0 - q) * (1.0 - table_.liquid_given_not));
    } else if (labels.at<uchar>(pixel_[j]) != 0) {
      a = ll_liquid_obs_liquid;
      e = ll_liquid_obs_edge;
      n = ll_liquid_obs_not;
    } else {
      a = ll_not_obs_liquid;
      e = ll_not_obs_edge;
      n = ll_not_obs_not;
    }
    base += n;
    delta[edge_bin_[j]] += e - n;
    delta[first_bin_[j]] += a - e;
  }
  std::vector<double> ll(bins_.count);
  double acc = 0.0;
  for (int b = 0; b < bins_.count; ++b) {
    acc += delta[b];
    ll[b] = base + acc;
  }
  return ll;
}

void ModelBasedObserver::CountLabels(const cv::Mat& labels, int bin, LabelRates& rates) const {
  if (labels.size() != size_ || (labels.type() != CV_8UC1 && labels.type() != CV_32FC1))
    throw InputError("labels: expected " + std::to_string(size_.width) + "x" +
                     std::to_string(size_.height) + ", 8-bit or float single-channel");
  const bool soft = labels.type() == CV_32FC1;
  for (std::size_t j = 0; j < pixel_.size(); ++j) {
    const int c = bin >= first_bin_[j] ? 2 : bin >= edge_bin_[j] ? 1 : 0;
    double p;
    if (soft) {
      p = labels.at<float>(pixel_[j]);
      if (!std::isfinite(p)) continue;
      p = std::clamp(p, 0.0, 1.0);
    } else {
      p = labels.at<uchar>(pixel_[j]) != 0 ? 1.0 : 0.0;
    }
    rates.pixels[c] += 1.0;
    rates.labelled[c] += p;
  }
  ++rates.frames;
}

cv::Mat ModelBasedObserver::ExpectedMask(int bin) const {
  cv::Mat mask(size_, CV_8UC1, cv::Scalar(0));
  for (std::size_t j = 0; j < pixel_.size(); ++j) {
    if (first_bin_[j] <= bin) mask.at<uchar>(pixel_[j]) = 255;
  }
  return mask;
}

}  // namespace decant::estimation
