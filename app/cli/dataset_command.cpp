#include <memory>
#include <sstream>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "decant/base/error.h"
#include "decant/base/staged_output.h"
#include "decant/dataset/catalog.h"
#include "decant/dataset/label_export.h"
#include "decant/dataset/sequence.h"
#include "decant/sensors/image_file.h"
#include "decant/sensors/thermal_image.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace decant::cli {
namespace fs = std::filesystem;

void AddDatasetCommand(CLI::App& app) {
  CLI::App* dataset = app.add_subcommand("dataset", "Inspect and validate recorded sequences");
  dataset->require_subcommand(1);

  CLI::App* exp = dataset->add_subcommand(
      "export", "Labels (COCO RLE, index masks) and volumes (CSV) for other tools");
  struct ExportArgs {
    std::string dir, coco, masks, volumes;
    bool overwrite = false;
  };
  auto ea = std::make_shared<ExportArgs>();
  exp->add_option("DIR", ea->dir, "Sequence directory")->required();
  exp->add_option("--coco", ea->coco, "Write the labels as a COCO file (uncompressed RLE)");
  exp->add_option("--index-masks", ea->masks, "Write index masks (0 background, 1 liquid) here");
  exp->add_option("--volumes", ea->volumes, "Write every volume column as one CSV");
  exp->add_flag("--overwrite", ea->overwrite, "Replace outputs that already exist");
  Bind(exp, [ea]() {
    if (ea->coco.empty() && ea->masks.empty() && ea->volumes.empty())
      throw CLI::ValidationError("give at least one of --coco, --index-masks, --volumes");
    // Every output is made under a temporary name beside it and put in place only when all of
    // them were made, so a refusal half-way (a bad anchors file) leaves nothing behind.
    StagedOutputs staged(ea->overwrite);
    const fs::path coco = ea->coco.empty() ? fs::path() : staged.Add(ea->coco);
    const fs::path masks = ea->masks.empty() ? fs::path() : staged.Add(ea->masks);
    const fs::path volumes = ea->volumes.empty() ? fs::path() : staged.Add(ea->volumes);
    Output out;
    std::ostringstream text;
    if (!ea->coco.empty()) {
      const auto r = dataset::ExportCoco(ea->dir, coco);
      out.json["coco"] = {
          {"file", ea->coco}, {"frames", r.frames}, {"corrected", r.corrected_frames}};
      text << "COCO: " << r.frames << " frames (" << r.corrected_frames << " corrected) to "
           << ea->coco << "\n";
    }
    if (!ea->masks.empty()) {
      const auto r = dataset::ExportIndexMasks(ea->dir, masks);
      out.json["index_masks"] = {{"dir", ea->masks}, {"frames", r.frames}};
      text << "index masks: " << r.frames << " frames to " << ea->masks << "\n";
    }
    if (!ea->volumes.empty()) {
      out.json["volumes"] = {{"file", ea->volumes},
                             {"columns", dataset::ExportVolumesCsv(ea->dir, volumes)}};
      text << "volumes to " << ea->volumes << "\n";
    }
    staged.Commit();
    out.text = text.str();
    return out;
  });

  CLI::App* list = dataset->add_subcommand(
      "list", "Every sequence under a folder: container, volumes, label status, what was computed");
  auto list_root = std::make_shared<std::string>();
  list->add_option("ROOT", *list_root, "Dataset folder")->required();
  Bind(list, [list_root]() {
    Output out;
    // One object, as every --json output: the sequences, and how many could not be read.
    nlohmann::json rows = nlohmann::json::array();
    int unreadable = 0;
    std::ostringstream text;
    for (const auto& s : dataset::ScanDataset(*list_root)) {
      if (!s.error.empty()) {
        rows.push_back({{"sequence", s.name}, {"error", s.error}});
        text << s.name << ": unreadable: " << s.error << "\n";
        ++unreadable;
        continue;
      }
      rows.push_back({{"sequence", s.name},
                      {"source", s.source},
                      {"container", s.container_id},
                      {"frames", s.frames},
                      {"seconds", s.duration_s},
                      {"initial_ml", s.initial_ml},
                      {"target_ml", s.target_ml},
                      {"final_ml", s.final_ml ? nlohmann::json(*s.final_ml) : nlohmann::json()},
                      {"labels", s.LabelStatus()},
                      {"ground_truth", s.ground_truth},
                      {"estimates", s.estimates}});
      text << s.name << ": " << s.source << ", " << s.container_id << ", " << s.frames
           << " frames, " << s.initial_ml << " ml in the source, target " << s.target_ml
           << " ml, labels " << s.LabelStatus() << (s.ground_truth ? ", ground truth" : "") << "\n";
    }
    out.json = {{"root", *list_root}, {"sequences", rows}, {"unreadable", unreadable}};
    out.text = text.str();
    return out;
  });

  CLI::App* info = dataset->add_subcommand("info", "Summarise a sequence");
  auto info_dir = std::make_shared<std::string>();
  info->add_option("DIR", *info_dir, "Sequence directory")->required();
  Bind(info, [info_dir]() {
    const dataset::SequenceReader reader(*info_dir);
    const auto& m = reader.meta();
    Output out;
    out.json = {{"frames", reader.frame_count()}, {"source", m.source},
                {"container", m.container_id},    {"has_truth", reader.has_truth()},
                {"seconds", reader.duration_s()}, {"initial_volume_ml", m.initial_volume_ml},
                {"target_ml", m.target_ml},       {"frame_rate_hz", m.frame_rate_hz}};
    std::ostringstream text;
    text << *info_dir << ": " << reader.frame_count() << " frames (" << reader.duration_s()
         << " s) of " << m.source << " data, container " << m.container_id << ", "
         << m.initial_volume_ml << " ml in the source, target " << m.target_ml << " ml"
         << (reader.has_truth() ? ", with truth" : "") << "\n";
    out.text = text.str();
    return out;
  });

  CLI::App* preview = dataset->add_subcommand(
      "preview",
      "Write one frame as a contact sheet: RGB, thermal, depth, and the liquid mask over RGB");
  struct PreviewArgs {
    std::string dir, out;
    int frame = 0;
  };
  auto p = std::make_shared<PreviewArgs>();
  preview->add_option("DIR", p->dir, "Sequence directory")->required();
  preview->add_option("--frame", p->frame, "Frame index")->capture_default_str();
  preview->add_option("--out", p->out, "PNG to write")->required();
  Bind(preview, [p]() {
    const dataset::SequenceReader reader(p->dir);
    const sensors::Frame f = reader.ReadFrame(p->frame);
    const auto& scale = reader.meta().thermal_scale;
    // Thermal: auto-ranged over valid pixels, inferno colour map, scaled to the RGB size.
    // A colour-only rig's sheet has a black panel where the thermal image would be.
    double lo = 0, hi = 0;
    cv::Mat thermal = cv::Mat::zeros(f.rgb.size(), CV_8UC3);
    if (!f.thermal.empty()) {
      thermal = sensors::ColouriseThermal(f.thermal, scale, &lo, &hi);
      cv::resize(thermal, thermal, f.rgb.size());
    }
    double dlo = 0, dhi = 0;
    const cv::Mat depth = sensors::ColouriseDepth(f.depth_mm, &dlo, &dhi);
    cv::Mat overlay = f.rgb.clone();
    if (!f.truth_mask.empty()) overlay.setTo(cv::Scalar(255, 80, 0), f.truth_mask);
    cv::Mat top, bottom, sheet;
    cv::hconcat(f.rgb, thermal, top);
    cv::hconcat(depth, overlay, bottom);
    cv::vconcat(top, bottom, sheet);
    sensors::WriteImage(p->out, sheet);
    Output out;
    out.json = {{"frame", p->frame},   {"out", p->out},       {"thermal_min_c", lo},
                {"thermal_max_c", hi}, {"depth_min_mm", dlo}, {"depth_max_mm", dhi}};
    if (f.thermal.empty()) out.json["thermal_min_c"] = out.json["thermal_max_c"] = nullptr;
    out.text = "wrote " + p->out + "\n";
    return out;
  });

  CLI::App* check =
      dataset->add_subcommand("check", "Validate a sequence: every frame read and checked");
  auto check_dir = std::make_shared<std::string>();
  check->add_option("DIR", *check_dir, "Sequence directory")->required();
  Bind(check, [check_dir]() {
    const dataset::CheckReport report = dataset::CheckSequence(*check_dir);
    if (!report.ok()) {
      std::string message =
          *check_dir + ": " + std::to_string(report.problems.size()) + " problem(s):";
      for (std::size_t i = 0; i < report.problems.size() && i < 20; ++i)
        message += "\n  " + report.problems[i];
      throw InputError(message);
    }
    Output out;
    out.json = {{"frames", report.frames}, {"ok", true}};
    out.text = *check_dir + ": ok, " + std::to_string(report.frames) + " frames\n";
    return out;
  });
}

}  // namespace decant::cli
