// decant-cli groundtruth, estimate and evaluate over simulated pours.
#include <fstream>
#include <map>
#include <string>

#include <gmock/gmock.h>
#include <nlohmann/json.hpp>

#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "support/cli_runner.h"
#include "support/csv_table.h"
#include "support/test_support.h"

namespace decant {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

TEST(EstimationCli, GroundTruthEstimateAndEvaluate) {
  testing::TempDir dir;
  const auto ds = dir / "ds";
  ASSERT_EQ(RunCli("sim record --container tan_mug --initial-ml 350 --target-ml 150 --seconds 25 "
                   "--seed 5 --out " +
                   (ds / "a").string())
                .status,
            0);
  // Whole pours, the paper's 25 s. A container Decant has never seen, given only as a solid mesh.
  ASSERT_EQ(RunCli("geometry export --container redgray_mug --out " + (dir / "unseen.stl").string())
                .status,
            0);
  ASSERT_EQ(
      RunCli("sim record --container-mesh " + (dir / "unseen.stl").string() +
             " --initial-ml 350 --target-ml 150 --seconds 25 --seed 6 --out " + (ds / "b").string())
          .status,
      0);
  // And a real scan (the YCB mug), whose origin is off its opening and whose interior bulges.
  ASSERT_EQ(
      RunCli("sim record --container-mesh " +
             (testing::TestDataDir() / "ycb" / "mug.obj").string() +
             " --initial-ml 350 --target-ml 150 --seconds 25 --seed 8 --out " + (ds / "c").string())
          .status,
      0);
  for (const char* s : {"a", "b", "c"}) {
    SCOPED_TRACE(s);
    const auto gt = RunCli("groundtruth " + (ds / s).string() + " --json");
    ASSERT_EQ(gt.status, 0) << gt.out;
    const auto g = nlohmann::json::parse(gt.out);
    EXPECT_EQ(g["frames"].get<int>(), 750);
    EXPECT_LE(g["rmse_vs_truth_ml"].get<double>(), 8.0);
    EXPECT_TRUE(fs::exists(ds / s / "groundtruth.csv"));
    const auto est =
        RunCli("estimate " + (ds / s).string() + " --method model-based-thermal --json");
    ASSERT_EQ(est.status, 0) << est.out;
    const auto e = nlohmann::json::parse(est.out);
    for (const char* key : {"frames", "rmse_ml", "mae_ml", "final_error_ml", "rmse_vs_truth_ml"}) {
      EXPECT_FALSE(e[key].is_null()) << key;
    }
    // The scan is filled above the labeller's plane (half its 81 mm), where the registration's
    // parallax once hid the labels' blur: along the thermal camera's rays only the blur is left
    // (RMSE 13.7 ml along the RGB rays, 16.0 along the thermal ones; its edge class, 12.4).
    const bool scan = std::string(s) == "c";
    EXPECT_LE(e["rmse_vs_truth_ml"].get<double>(), scan ? 17.0 : 15.0);
    EXPECT_TRUE(fs::exists(ds / s / "estimates" / "model-based-thermal.csv"));
    if (scan) {
      const auto edge = RunCli("estimate " + (ds / s).string() +
                               " --method model-based-thermal --label-edge-px 1 "
                               "--liquid-given-edge 0.8 --json");
      ASSERT_EQ(edge.status, 0) << edge.out;
      EXPECT_LE(nlohmann::json::parse(edge.out)["rmse_vs_truth_ml"].get<double>(), 13.5);
    }
  }
  // A person's scale anchors (the labels panel's) move the ground truth towards them: here every
  // reading after the pour is said to be 30 ml more than the scale recorded.
  {
    auto last_volume = [&] {
      return testing::CsvTable::Read(ds / "a" / "groundtruth.csv").LastNumber("volume_ml");
    };
    const double before = last_volume();
    std::map<int, double> anchors;
    const dataset::SequenceReader reader(ds / "a");
    for (const auto& r : reader.records()) {
      if (r.index >= 600 && r.scale_ml) anchors[r.index] = *r.scale_ml + 30.0;
    }
    ASSERT_GE(anchors.size(), 20u);
    dataset::LabelLayer(ds / "a").SaveScaleAnchors(anchors, "test anchors");
    ASSERT_EQ(RunCli("groundtruth " + (ds / "a").string()).status, 0);
    EXPECT_GT(last_volume(), before + 15.0);
    std::ifstream provenance(ds / "a" / "groundtruth.json");
    EXPECT_EQ(nlohmann::json::parse(provenance)["scale_anchors"].get<std::size_t>(),
              anchors.size());
    dataset::LabelLayer(ds / "a").SaveScaleAnchors({}, "test: anchors removed");
    ASSERT_EQ(RunCli("groundtruth " + (ds / "a").string()).status, 0);
    EXPECT_NEAR(last_volume(), before, 1e-6);
  }
  // A transition learned from the ground truth, saved with where it came from, used by the filter.
  const auto tr =
      RunCli("train-transition " + ds.string() + " --out " + (dir / "T.json").string() + " --json");
  ASSERT_EQ(tr.status, 0) << tr.out;
  EXPECT_NE(nlohmann::json::parse(tr.out)["provenance"].get<std::string>().find("3 sequence(s)"),
            std::string::npos);
  const auto learned = RunCli("estimate " + (ds / "a").string() + " --transition " +
                              (dir / "T.json").string() + " --json");
  ASSERT_EQ(learned.status, 0);
  EXPECT_LE(nlohmann::json::parse(learned.out)["rmse_vs_truth_ml"].get<double>(), 15.0);
  EXPECT_EQ(RunCli("estimate " + (ds / "a").string() + " --transition " +
                   (dir / "T.json").string() + " --bins 40")
                .status,
            3);
  // The source's outflow, fitted to the same pours' ground truth (never the simulator's truth):
  // how fast the target fills at each wrist angle, for the colour estimators' filter.
  const auto of = RunCli("train-outflow " + ds.string() + " --out " +
                         (dir / "outflow.json").string() + " --json");
  ASSERT_EQ(of.status, 0) << of.out;
  const auto outflow = nlohmann::json::parse(of.out);
  EXPECT_EQ(outflow["fit"]["sequences"], 3);
  EXPECT_EQ(outflow["fit"]["frames"], 3 * 750);
  EXPECT_LT(outflow["fit"]["rmse_ml"].get<double>(), 10.0);
  EXPECT_THAT(outflow["provenance"].get<std::string>(), ::testing::HasSubstr("(groundtruth)"));
  EXPECT_TRUE(fs::exists(dir / "outflow.json"));
  // The paper's thermal estimate takes none, refused before the sequence is read.
  EXPECT_THAT(RunCli("estimate " + (dir / "no-such-sequence").string() + " --outflow " +
                     (dir / "outflow.json").string() + " 2>&1 | cat")
                  .out,
              ::testing::HasSubstr("goes with the colour estimators"));
  // The options are refused before the sequence is read: the same for a sequence that is not
  // there, and for a network that is not there.
  const std::string missing = (dir / "no-such-sequence").string();
  const std::string other_bins =
      "estimate " + missing + " --transition " + (dir / "T.json").string() + " --bins 40";
  EXPECT_EQ(RunCli(other_bins).status, 3);
  EXPECT_THAT(RunCli(other_bins + " 2>&1 | cat").out,
              ::testing::HasSubstr("its bins (20 over 0-400 ml) differ from the estimator's (40 "
                                   "over 0-400 ml)"));
  EXPECT_THAT(
      RunCli("estimate " + missing + " --method model-free --model no-such-model 2>&1 | cat").out,
      ::testing::HasSubstr("--model 'no-such-model'"));
  // An observation table fitted to how the labels fall on these pours, used by the filter.
  const auto ob = RunCli("train-observation " + ds.string() + " --every 20 --out " +
                         (dir / "O.json").string() + " --json");
  ASSERT_EQ(ob.status, 0) << ob.out;
  const auto table = nlohmann::json::parse(ob.out);
  EXPECT_EQ(table["edge_px"], 1);
  EXPECT_GT(table["liquid_given_liquid"].get<double>(), table["liquid_given_edge"].get<double>());
  EXPECT_GT(table["liquid_given_edge"].get<double>(), table["liquid_given_not"].get<double>());
  EXPECT_TRUE(table["per_container"].contains("tan_mug"));
  EXPECT_NE(table["provenance"].get<std::string>().find("labels against truth"), std::string::npos);
  const auto observed = RunCli("estimate " + (ds / "a").string() + " --observation " +
                               (dir / "O.json").string() + " --json");
  ASSERT_EQ(observed.status, 0);
  EXPECT_LE(nlohmann::json::parse(observed.out)["rmse_vs_truth_ml"].get<double>(), 15.0);
  std::ofstream(dir / "bad.json") << R"({"format": "decant-observation-table", "format_version": 1,
      "liquid_given_liquid": 0.9, "liquid_given_not": 2})";
  EXPECT_EQ(
      RunCli("estimate " + (ds / "a").string() + " --observation " + (dir / "bad.json").string())
          .status,
      3);
  const auto ev = RunCli("evaluate " + ds.string() + " --methods model-based-thermal --out " +
                         (dir / "eval").string() + " --json");
  ASSERT_EQ(ev.status, 0) << ev.out;
  const auto j = nlohmann::json::parse(ev.out);
  EXPECT_TRUE(j["methods"]["model-based-thermal"]["per_container"].contains("tan_mug"));
  EXPECT_LE(j["methods"]["model-based-thermal"]["overall"]["rmse_vs_truth_ml"].get<double>(), 15.0);
  EXPECT_TRUE(fs::exists(dir / "eval" / "tan_mug.png"));
  EXPECT_TRUE(fs::exists(dir / "eval" / "evaluation.json"));
  EXPECT_EQ(RunCli("estimate " + (ds / "a").string() + " --method magic").status, 2);
  EXPECT_EQ(
      RunCli("evaluate " + dir.path().string() + "/nothing --out " + (dir / "x").string()).status,
      3);
}

}  // namespace
}  // namespace decant
