#include "ui/models/volume_series.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "decant/dataset/sequence.h"

namespace decant::ui {
namespace {

// The given column of a small CSV with a header, as numbers (NaN where unreadable).
std::vector<double> Column(const std::filesystem::path& csv, const std::string& name) {
  std::ifstream in(csv);
  std::vector<double> out;
  if (!in) return out;
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');)
    header.push_back(h);
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) return out;
  const auto col = static_cast<std::size_t>(it - header.begin());
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string cell;
    for (std::size_t c = 0; c <= col && std::getline(ls, cell, ','); ++c) {
    }
    try {
      out.push_back(std::stod(cell));
    } catch (...) {
      out.push_back(std::nan(""));
    }
  }
  return out;
}

}  // namespace

double VolumeSeries::max_ml() const {
  double m = 50.0;
  auto grow = [&m](const std::vector<double>& v) {
    for (double x : v) {
      if (std::isfinite(x)) m = std::max(m, x);
    }
  };
  grow(truth_ml);
  grow(groundtruth_ml);
  for (const auto& [name, v] : estimates_ml)
    grow(v);
  for (const auto& [t, v] : scale_ml)
    m = std::max(m, v);
  return m;
}

VolumeSeries LoadVolumeSeries(const std::filesystem::path& dir) {
  const dataset::SequenceReader reader(dir);
  VolumeSeries s;
  for (const auto& r : reader.records()) {
    s.time_s.push_back(r.time_s);
    if (r.truth) s.truth_ml.push_back(r.truth->target_ml);
    if (r.scale_ml) s.scale_ml.emplace_back(r.time_s, *r.scale_ml);
  }
  const auto gt = Column(dir / "groundtruth.csv", "volume_ml");
  if (gt.size() == s.time_s.size()) s.groundtruth_ml = gt;
  if (std::filesystem::is_directory(dir / "estimates")) {
    for (const auto& e : std::filesystem::directory_iterator(dir / "estimates")) {
      if (e.path().extension() != ".csv") continue;
      const auto v = Column(e.path(), "estimate_ml");
      if (v.size() == s.time_s.size()) s.estimates_ml[e.path().stem().string()] = v;
    }
  }
  return s;
}

}  // namespace decant::ui
