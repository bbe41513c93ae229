#include <cmath>
#include <memory>
#include <optional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/calibration/intrinsics.h"
#include "decant/calibration/thermal_to_rgb.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/pipeline.h"
#include "decant/geometry/container.h"
#include "decant/perception/container_locator.h"
#include "decant/perception/thermal_labels.h"
#include "decant/sensors/image_file.h"
#include "decant/sensors/regions.h"

namespace decant::cli {
namespace {

namespace fs = std::filesystem;

geometry::Container SequenceContainer(const dataset::SequenceReader& sequence,
                                      const std::string& id, const std::string& mesh) {
  return eval::SequenceContainer(sequence, FindResourceDir(), id, mesh);
}

double WrapAngle(double a) {
  return std::remainder(a, 2.0 * M_PI);
}

bool Symmetric(const geometry::Container& c) {
  return c.definition().profile && !c.definition().profile->handle;
}

void AddDetect(CLI::App* calibrate) {
  CLI::App* cmd = calibrate->add_subcommand(
      "detect", "Report which images show the checkerboard (RGB or thermal)");
  struct Args {
    std::string images, board;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--images", a->images, "Folder of images")->required();
  cmd->add_option("--board", a->board, "Inner corners, COLSxROWS")->required();
  Bind(cmd, [a]() {
    const auto board = calibration::ParseBoard(a->board, 0.01);
    Output out;
    nlohmann::json images = nlohmann::json::array();
    int found = 0;
    std::ostringstream text;
    for (const auto& img : calibration::LoadImages(a->images)) {
      const auto d = calibration::FindBoard(img.image, board);
      found += d.found ? 1 : 0;
      images.push_back(
          {{"name", img.name}, {"found", d.found}, {"method", d.method}, {"reason", d.reason}});
      text << "  " << img.name << ": " << (d.found ? "found (" + d.method + ")" : d.reason) << "\n";
    }
    out.json = {{"images", images}, {"found", found}, {"total", images.size()}};
    out.text = "board found in " + std::to_string(found) + " of " + std::to_string(images.size()) +
               " images\n" + text.str();
    return out;
  });
}

void AddCalibrate(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("calibrate", "Thermal-to-RGB registration from heated-checkerboard pairs");
  struct Args {
    std::string pairs, out, model = "affine", board = "8x6";
    double square_m = 0.03;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--pairs", a->pairs, "Folder with rgb/ and thermal/ images of the same names");
  cmd->add_option("--out", a->out, "Calibration YAML to write");
  cmd->add_option("--model", a->model, "Mapping model")
      ->check(CLI::IsMember({"affine", "homography"}))
      ->capture_default_str();
  cmd->add_option("--board", a->board, "Inner corners, COLSxROWS")->capture_default_str();
  cmd->add_option("--square-m", a->square_m, "Square size, m")->capture_default_str();
  Bind(cmd, [a]() {
    if (a->pairs.empty() || a->out.empty())
      throw CLI::ValidationError("--pairs and --out are required");
    calibration::ThermalCalibrationOptions o;
    o.model = calibration::ParseMappingModel(a->model);
    o.board = calibration::ParseBoard(a->board, a->square_m);
    const auto pairs = calibration::LoadImagePairs(a->pairs);
    const auto cal = calibration::CalibrateThermalToRgb(pairs, o);
    cal.Save(a->out);
    Output out;
    out.json = {{"model", a->model},
                {"views_used", cal.views_used()},
                {"views_rejected", cal.views_rejected()},
                {"rms_px", cal.rms_px},
                {"out", a->out}};
    nlohmann::json views = nlohmann::json::array();
    std::ostringstream text;
    text << "thermal-to-RGB " << a->model << ": " << cal.views_used() << " views used, "
         << cal.views_rejected() << " rejected, RMS " << cal.rms_px << " px; wrote " << a->out
         << "\n";
    for (const auto& v : cal.views) {
      views.push_back(
          {{"name", v.name}, {"used", v.used}, {"rms_px", v.rms_px}, {"reason", v.reason}});
      text << "  " << v.name << ": " << (v.used ? "used" : "rejected") << ", rms " << v.rms_px
           << " px" << (v.reason.empty() ? "" : " (" + v.reason + ")") << "\n";
    }
    out.json["views"] = views;
    out.text = text.str();
    return out;
  });

  AddDetect(cmd);
  CLI::App* intr = cmd->add_subcommand(
      "intrinsics", "One camera's intrinsics from checkerboard images (ROS camera_info YAML)");
  struct IntrArgs {
    std::string images, out, board, name = "camera";
    double square_m = 0.025;
    bool fix_aspect = false;
  };
  auto b = std::make_shared<IntrArgs>();
  intr->add_option("--images", b->images, "Folder of checkerboard images")->required();
  intr->add_option("--board", b->board, "Inner corners, COLSxROWS (e.g. 9x6)")->required();
  intr->add_option("--square-m", b->square_m, "Square size, m")->required();
  intr->add_option("--out", b->out, "camera_info YAML to write")->required();
  intr->add_option("--camera-name", b->name, "camera_name in the YAML")->capture_default_str();
  intr->add_flag("--fix-aspect", b->fix_aspect, "Keep fx = fy");
  Bind(intr, [b]() {
    calibration::IntrinsicsOptions o;
    o.board = calibration::ParseBoard(b->board, b->square_m);
    o.fix_aspect = b->fix_aspect;
    const auto r = calibration::CalibrateIntrinsics(calibration::LoadImages(b->images), o);
    calibration::WriteCameraInfoYaml(b->out, b->name, r);
    Output out;
    out.json = {{"views_used", r.used.size()},
                {"rms_px", r.rms_px},
                {"fx", r.K(0, 0)},
                {"fy", r.K(1, 1)},
                {"cx", r.K(0, 2)},
                {"cy", r.K(1, 2)},
                {"out", b->out}};
    nlohmann::json rejected = nlohmann::json::array();
    for (const auto& [name, why] : r.rejected)
      rejected.push_back({{"name", name}, {"reason", why}});
    out.json["rejected"] = rejected;
    std::ostringstream text;
    text << "intrinsics from " << r.used.size() << " views: fx " << r.K(0, 0) << " fy " << r.K(1, 1)
         << " cx " << r.K(0, 2) << " cy " << r.K(1, 2) << ", RMS " << r.rms_px << " px; wrote "
         << b->out << "\n";
    out.text = text.str();
    return out;
  });
}

struct Located {
  perception::LocateResult result;
  std::optional<double> position_error_m, yaw_error_rad, inner_iou, outer_iou, container_iou;
};

Located LocateIn(const dataset::SequenceReader& reader, int frame,
                 const geometry::Container& container) {
  const sensors::Frame f = reader.ReadFrame(frame, dataset::kDepth);
  Located l;
  l.result =
      perception::LocateContainer(f.depth_mm, reader.meta().depth, container, reader.meta().rgb);
  const auto& truth = reader.meta().truth;
  if (l.result.ok() && truth.contains("X_WR")) {
    const Eigen::Isometry3d X_WR =
        sensors::FromRowMajor(truth["X_WR"].get<std::array<double, 16>>());
    l.position_error_m = (X_WR.translation() - l.result.X_WR.translation()).norm();
    if (!Symmetric(container) && !l.result.yaw_ambiguous) {
      l.yaw_error_rad = std::abs(
          WrapAngle(std::atan2(X_WR.linear()(1, 0), X_WR.linear()(0, 0)) - l.result.yaw_rad));
    }
    const fs::path regions_path = reader.dir() / "truth_regions.png";
    if (fs::exists(regions_path)) {
      const cv::Mat truth_regions =
          sensors::ReadImage(regions_path, cv::IMREAD_GRAYSCALE, "truth regions");
      l.inner_iou = perception::MaskIoU(truth_regions == sensors::kRegionInner,
                                        l.result.regions == sensors::kRegionInner);
      l.outer_iou = perception::MaskIoU(truth_regions == sensors::kRegionOuter,
                                        l.result.regions == sensors::kRegionOuter);
      l.container_iou = perception::MaskIoU(truth_regions > 0, l.result.regions > 0);
    }
  }
  return l;
}

void AddLocate(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("locate", "Find the target container in a sequence's depth image");
  struct Args {
    std::string seq, container, mesh;
    int frame = 0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("SEQ", a->seq, "Sequence directory")->required();
  cmd->add_option("--frame", a->frame, "Frame whose depth to use")->capture_default_str();
  cmd->add_option("--container", a->container, "Built-in container (default: the sequence's)");
  cmd->add_option("--container-mesh", a->mesh, "Solid mesh of the container");
  Bind(cmd, [a]() {
    const dataset::SequenceReader reader(a->seq);
    const geometry::Container container = SequenceContainer(reader, a->container, a->mesh);
    const Located l = LocateIn(reader, a->frame, container);
    const auto& r = l.result;
    if (r.ok()) {
      sensors::WriteImage(fs::path(a->seq) / "regions.png", r.regions);
    }
    Output out;
    const Eigen::Vector3d p = r.X_WR.translation();
    out.json = {{"status", perception::ToString(r.status)},
                {"message", r.message},
                {"position_m", {p.x(), p.y(), p.z()}},
                {"yaw_rad", r.yaw_rad},
                {"yaw_ambiguous", r.yaw_ambiguous},
                {"fit_rmse_m", r.fit_rmse_m},
                {"cluster_points", r.cluster_points},
                {"seconds", r.seconds},
                {"position_error_m", OptionalJson(l.position_error_m)},
                {"yaw_error_rad", OptionalJson(l.yaw_error_rad)},
                {"inner_region_iou", OptionalJson(l.inner_iou)},
                {"outer_region_iou", OptionalJson(l.outer_iou)},
                {"container_region_iou", OptionalJson(l.container_iou)}};
    for (const auto& [stage, seconds] : r.stage_seconds)
      out.json["stages"][stage] = seconds;
    if (!r.ok()) throw InputError("locate: " + r.message);
    std::ostringstream text;
    text << r.message << "; at (" << p.x() << ", " << p.y() << ", " << p.z() << ") m, yaw "
         << r.yaw_rad << " rad, in " << r.seconds << " s\n";
    if (l.position_error_m)
      text << "  vs truth: position " << *l.position_error_m * 1000 << " mm\n";
    out.text = text.str();
    return out;
  });
}

void AddLabel(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "label", "Label liquid in every frame from the thermal camera (writes labels/)");
  struct Args {
    std::string seq, calibration, container, mesh;
    double offset_c = 0.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("SEQ", a->seq, "Sequence directory")->required();
  cmd->add_option("--calibration", a->calibration,
                  "Thermal-to-RGB calibration YAML (default: the sequence's, or its cameras)");
  cmd->add_option("--offset-c", a->offset_c,
                  "Raise (or lower) the adaptive threshold by this, degrees")
      ->capture_default_str();
  cmd->add_option("--container", a->container, "Built-in container (default: the sequence's)");
  cmd->add_option("--container-mesh", a->mesh, "Solid mesh of the container");
  Bind(cmd, [a]() {
    const dataset::SequenceReader probe(a->seq);
    eval::SequenceContext context(
        a->seq, eval::SequenceContainer(probe, FindResourceDir(), a->container, a->mesh));
    perception::ThermalLabelOptions o;
    o.offset_c = a->offset_c;
    const eval::LabelStats stats = context.WriteThermalLabels(a->calibration, o);
    Output out;
    out.json = {{"frames", stats.frames},
                {"frames_with_liquid", stats.frames_with_liquid},
                {"mean_iou", OptionalJson(stats.mean_iou)},
                {"mean_iou_in_container", OptionalJson(stats.mean_iou_in_container)},
                {"calibration", stats.calibration},
                {"region", stats.region}};
    std::ostringstream text;
    text << "labelled " << stats.frames << " frames into "
         << (fs::path(a->seq) / "labels").string();
    if (stats.mean_iou)
      text << "; mean IoU against truth " << *stats.mean_iou << " over " << stats.frames_with_liquid
           << " frames";
    text << "\n";
    out.text = text.str();
    return out;
  });
}

}  // namespace

void AddPerceptionCommands(CLI::App& app) {
  AddCalibrate(app);
  AddLocate(app);
  AddLabel(app);
}

}  // namespace decant::cli
