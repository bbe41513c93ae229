#include "decant/dataset/catalog.h"

#include <algorithm>

#include "decant/base/error.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"

namespace decant::dataset {
namespace fs = std::filesystem;

namespace {

int CountPngs(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".png") ++n;
  }
  return n;
}

SequenceSummary Summarise(const fs::path& dir, const fs::path& root) {
  SequenceSummary s;
  s.dir = dir;
  s.name = dir == root ? dir.filename().string() : fs::relative(dir, root).string();
  try {
    const SequenceReader reader(dir);
    const SequenceMeta& m = reader.meta();
    s.source = m.source;
    s.container_id = m.container_id;
    s.frames = reader.frame_count();
    s.duration_s = reader.duration_s();
    s.initial_ml = m.initial_volume_ml;
    s.target_ml = m.target_ml;
    for (auto it = reader.records().rbegin(); it != reader.records().rend(); ++it) {
      if (it->scale_ml) {
        s.final_ml = *it->scale_ml;
        break;
      }
    }
    if (!s.final_ml && !reader.records().empty() && reader.records().back().truth)
      s.final_ml = reader.records().back().truth->target_ml;
    s.thermal_labels = CountPngs(LabelsDir(dir));
    s.edited_labels = static_cast<int>(LabelLayer(dir).EditedFrames().size());
    s.ground_truth = fs::exists(GroundTruthPath(dir));
    s.estimates = EstimateNames(dir);
  } catch (const std::exception& e) {
    // InputError, and what the filesystem throws (a folder it may not read): listed, not fatal.
    s.error = e.what();
  }
  return s;
}

void Scan(const fs::path& dir, const fs::path& root, int depth_left,
          std::vector<SequenceSummary>* out) {
  if (fs::exists(dir / "meta.json")) {
    out->push_back(Summarise(dir, root));
    return;  // a sequence's own folders (rgb/, labels/ ...) hold no sequences
  }
  if (depth_left <= 0) return;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_directory(ec)) Scan(e.path(), root, depth_left - 1, out);
  }
}

}  // namespace

std::string SequenceSummary::LabelStatus() const {
  if (thermal_labels == 0 && edited_labels == 0) return "none";
  std::string text = "thermal " + std::to_string(thermal_labels) + "/" + std::to_string(frames);
  if (edited_labels > 0) text += ", " + std::to_string(edited_labels) + " corrected";
  return text;
}

std::vector<SequenceSummary> ScanDataset(const fs::path& root, int max_depth) {
  if (!fs::is_directory(root)) throw InputError("dataset '" + root.string() + "': not a directory");
  std::vector<SequenceSummary> out;
  Scan(root, root, max_depth, &out);
  std::sort(out.begin(), out.end(),
            [](const SequenceSummary& a, const SequenceSummary& b) { return a.name < b.name; });
  return out;
}

}  // namespace decant::dataset
