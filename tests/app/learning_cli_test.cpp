// decant-cli train detector, detect, evaluate --detectors and pour --estimator
// model-based-detector, end to end on a short simulated pour: CI's smoke training.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>

#include <gmock/gmock.h>
#include <nlohmann/json.hpp>

#include "support/cli_runner.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace decant::testing {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

json Json(const CliResult& r) {
  EXPECT_FALSE(r.out.empty());
  return json::parse(r.out);
}

// `command` with its first `from` replaced by `to`.
std::string Replaced(std::string command, const std::string& from, const std::string& to) {
  command.replace(command.find(from), from.size(), to);
  return command;
}

// --init-from fine-tunes the network `train` made in `model` (weights hashing to `hash`): the
// command again, into `tuned` and with `iterations` replaced as given, starts from those weights
// (named in the new model's provenance) and moves them; with `shape` replaced as given (another
// shape) it is refused. Returns the fine-tuning command, without its --init-from.
std::string ExpectInitFromContinues(const std::string& train, const fs::path& model,
                                    const fs::path& tuned,
                                    const std::pair<std::string, std::string>& iterations,
                                    const std::pair<std::string, std::string>& shape,
                                    const json& hash) {
  const std::string tune = Replaced(Replaced(train, model.string(), tuned.string()),
                                    iterations.first, iterations.second);
  const CliResult t = RunCli(tune + " --init-from " + model.string());
  EXPECT_EQ(t.status, 0) << t.out;
  if (t.status != 0) return tune;
  EXPECT_NE(Json(t)["weights_hash"], hash);
  json tuned_info;
  std::ifstream(tuned / "model.json") >> tuned_info;
  EXPECT_EQ(tuned_info["training"]["init_from_weights"], hash);
  EXPECT_EQ(
      RunCli(Replaced(tune, shape.first, shape.second) + " --init-from " + model.string()).status,
      3);
  return tune;
}

class LearningCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    // Two short pours, labelled by the thermal labeller: one to train on, one held out.
    for (int k = 0; k < 2; ++k) {
      const fs::path seq = dir_->path() / "data" / ("seq_" + std::to_string(k));
      RecordPour(seq, "tan_mug", 350, 6.0, 40 + k);
      ASSERT_EQ(RunCli("label " + seq.string() + " --json").status, 0);
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path Data() { return dir_->path() / "data"; }
  static fs::path Root() { return dir_->path(); }
  static TempDir* dir_;
};
TempDir* LearningCli::dir_ = nullptr;

TEST_F(LearningCli, TrainsDetectsAndEvaluatesATinyDetector) {
  const fs::path model = Root() / "tiny-lstm";
  const std::string train = "train detector " + Data().string() + " --arch lstm --out " +
                            model.string() +
                            " --iterations 8 --input-size 32 --batch 2 --unroll 3 --seed 3 "
                            "--learning-rate 1e-3 --val-fraction 0.5 --threads 2 --quiet --json";
  const CliResult r = RunCli(train);
  ASSERT_EQ(r.status, 0) << r.out;
  const json j = Json(r);
  EXPECT_EQ(j["iterations"], 8);
  EXPECT_EQ(j["train_sequences"], 1);
  EXPECT_EQ(j["validation_sequences"], 1);
  EXPECT_GT(j["seconds_per_iteration"].get<double>(), 0.0);
  ASSERT_TRUE(fs::exists(model / "model.json"));
  ASSERT_TRUE(fs::exists(model / "weights.pt"));
  json info;
  std::ifstream(model / "model.json") >> info;
  EXPECT_EQ(info["arch"], "lstm");
  EXPECT_EQ(info["dataset"]["sequences"].size(), 1u);
  EXPECT_EQ(info["training"]["learning_rate"], 1e-3);
  // Validated on the held-out pour, every frame of it.
  EXPECT_EQ(info["validation"]["frames"], 180);
  EXPECT_EQ(info["validation"]["sequences"].size(), 1u);
  EXPECT_NE(info["validation"]["sequences"][0], info["dataset"]["sequences"][0]);
  EXPECT_EQ(info["weights_hash"], j["weights_hash"]);

  // The same command again from scratch gives the same weights (seeded), and --resume from the
  // final checkpoint has nothing left to do and keeps them.
  const fs::path again = Root() / "tiny-lstm-again";
  std::string train_again = train;
  train_again.replace(train_again.find(model.string()), model.string().size(), again.string());
  const json j2 = Json(RunCli(train_again));
  EXPECT_EQ(j2["weights_hash"], j["weights_hash"]);
  const json j3 = Json(RunCli(train + " --resume"));
  EXPECT_EQ(j3["resumed_from"], 8);
  EXPECT_EQ(j3["weights_hash"], j["weights_hash"]);

  // --init-from fine-tunes a trained detector; a network of another shape is refused before any
  // loading.
  ExpectInitFromContinues(train, model, Root() / "tiny-lstm-tuned",
                          {"--iterations 8", "--iterations 2"},
                          {"--input-size 32", "--input-size 40"}, j["weights_hash"]);

  // detect writes every frame's P(liquid) and says how it did.
  const fs::path seq = Data() / "seq_1";
  const CliResult d = RunCli("detect " + seq.string() + " --model " + model.string() + " --json");
  ASSERT_EQ(d.status, 0) << d.out;
  const json dj = Json(d);
  EXPECT_EQ(dj["frames"], 180);
  EXPECT_TRUE(dj["ap_vs_thermal"].is_number());
  EXPECT_TRUE(dj["ap_vs_truth"].is_number());
  EXPECT_GT(dj["ms_per_frame"].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(seq / "detections" / "tiny-lstm" / "000179.png"));
  EXPECT_TRUE(fs::exists(seq / "detections" / "tiny-lstm" / "detections.json"));

  // evaluate --detectors: the precision-recall curves, the thermal labels' among them.
  const fs::path eval_dir = Root() / "eval";
  const CliResult e = RunCli("evaluate " + Data().string() + " --methods none --detectors " +
                             model.string() + " --out " + eval_dir.string() + " --json");
  ASSERT_EQ(e.status, 0) << e.out;
  const json ej = Json(e);
  EXPECT_TRUE(ej["detectors"]["tiny-lstm"]["vs_truth"]["ap"].is_number());
  const double thermal_ap = ej["detectors"]["thermal"]["vs_truth"]["ap"].get<double>();
  EXPECT_GT(thermal_ap, 0.5) << "the thermal labels are good against the truth";
  EXPECT_TRUE(fs::exists(eval_dir / "pr.png"));
  EXPECT_TRUE(fs::exists(eval_dir / "pr.json"));

  // A model of another architecture than the one asked for is refused, naming both.
  EXPECT_EQ(RunCli("pour --backend sim --container tan_mug --target-ml 100 --initial-ml 350 "
                   "--estimator model-based-detector --detector cnn --model " +
                   model.string() + " --out " + (Root() / "refused").string() + " --json")
                .status,
            3);
  // A missing model is bad input, named.
  EXPECT_EQ(RunCli("detect " + seq.string() + " --model no-such-model --json").status, 3);
  // Resuming without a checkpoint is refused.
  EXPECT_EQ(RunCli("train detector " + Data().string() + " --out " + (Root() / "none").string() +
                   " --iterations 2 --input-size 32 --resume --quiet --json")
                .status,
            3);
}

TEST_F(LearningCli, PoursWithTheNetworkDetectorAndRecordsItsEstimates) {
  const fs::path model = Root() / "tiny-cnn";
  ASSERT_EQ(RunCli("train detector " + Data().string() + " --arch cnn --out " + model.string() +
                   " --iterations 3 --input-size 32 --batch 1 --unroll 2 --val-fraction 0 "
                   "--quiet --json")
                .status,
            0);
  const fs::path pour = Root() / "pour";
  const CliResult r = RunCli(
      "pour --backend sim --container tan_mug --target-ml 100 --initial-ml 350 --seed 2 "
      "--estimator model-based-detector --detector cnn --model " +
      model.string() + " --out " + pour.string() + " --fault-frames-stop-s 3 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const json j = Json(r);
  EXPECT_TRUE(j["error"].get<std::string>().empty()) << j.dump();
  // The cameras fall silent at 3 s (to keep the test short): a safe stop, the cup upright.
  EXPECT_TRUE(j["safety_stop"].get<bool>()) << j.dump();
  EXPECT_TRUE(fs::exists(pour / "estimates" / "model-based-detector-live.csv"));
  EXPECT_FALSE(fs::exists(pour / "labels")) << "network detections are not thermal labels";
  json meta;
  std::ifstream(pour / "meta.json") >> meta;
  EXPECT_EQ(meta["producer"]["detector"], "cnn");
}

TEST_F(LearningCli, TrainsAVolumeNetworkThenEstimatesEvaluatesAndPoursModelFree) {
  const fs::path detector = Root() / "tiny-det";
  ASSERT_EQ(RunCli("train detector " + Data().string() + " --arch cnn --out " + detector.string() +
                   " --iterations 3 --input-size 32 --batch 1 --unroll 2 --val-fraction 0 "
                   "--quiet --json")
                .status,
            0);
  // The volume network: its detector's detections and the ground truth are made first, where
  // missing; P(v | v~) is counted on the held-out pour.
  const fs::path model = Root() / "tiny-mf";
  const std::string train = "train volume " + Data().string() + " --arch mf --inputs det " +
                            "--detector " + detector.string() + " --out " + model.string() +
                            " --iterations 4 --input-size 32 --window 3 --window-stride 2 "
                            "--batch 2 --val-fraction 0.5 --seed 4 --threads 2 --quiet --json";
  const CliResult r = RunCli(train);
  ASSERT_EQ(r.status, 0) << r.out;
  const json j = Json(r);
  EXPECT_EQ(j["variant"], "mf-det");
  EXPECT_EQ(j["iterations"], 4);
  EXPECT_EQ(j["train_sequences"], 1);
  for (const char* seq : {"seq_0", "seq_1"}) {
    EXPECT_TRUE(fs::exists(Data() / seq / "groundtruth.csv"));
    EXPECT_TRUE(fs::exists(Data() / seq / "detections" / "tiny-det" / "detections.json"));
  }
  json info;
  std::ifstream(model / "model.json") >> info;
  EXPECT_EQ(info["kind"], "volume");
  EXPECT_EQ(info["detector"], "tiny-det");
  EXPECT_EQ(info["window_stride"], 2);
  EXPECT_EQ(info["validation"]["frames"], 180);
  ASSERT_EQ(info["confusion"].size(), 100u);
  double counted = 0.0;
  for (const auto& row : info["confusion"])
    for (const auto& v : row)
      counted += v.get<double>();
  EXPECT_NEAR(counted, 180.0, 1e-6) << "every held-out frame counted once";

  // The model-based estimator's table for these detections, fitted to them rather than to the
  // thermal labels (which mark almost nothing outside the liquid; an untrained detector does).
  const auto fit = [&](const std::string& extra) {
    const CliResult f =
        RunCli("train-observation " + Data().string() + " --from groundtruth --every 10 --out " +
               (Root() / "table.json").string() + extra + " --json");
    EXPECT_EQ(f.status, 0) << f.out;
    return f.status == 0 ? Json(f) : json();
  };
  const json by_detections = fit(" --detections tiny-det"), by_labels = fit("");
  EXPECT_THAT(by_detections.value("provenance", ""),
              ::testing::HasSubstr("detections by tiny-det against groundtruth"));
  EXPECT_GT(std::abs(by_detections.value("liquid_given_not", 0.0) -
                     by_labels.value("liquid_given_not", 0.0)),
            0.05)
      << by_detections.dump() << by_labels.dump();
  EXPECT_EQ(RunCli("train-observation " + Data().string() + " --detections no-such --out " +
                   (Root() / "none.json").string())
                .status,
            3);
  // Seeded: the same command from scratch gives the same weights.
  const fs::path again = Root() / "tiny-mf-again";
  std::string train_again = train;
  train_again.replace(train_again.find(model.string()), model.string().size(), again.string());
  EXPECT_EQ(Json(RunCli(train_again))["weights_hash"], j["weights_hash"]);
  // --init-from continues a trained network (every layer, named in the provenance); another
  // window is refused before the data are prepared, and so is --tower-from beside it.
  const std::string tune = ExpectInitFromContinues(train, model, Root() / "tiny-mf-tuned",
                                                   {"--iterations 4", "--iterations 1"},
                                                   {"--window 3", "--window 4"}, j["weights_hash"]);
  EXPECT_EQ(
      RunCli(tune + " --init-from " + model.string() + " --tower-from " + model.string()).status,
      3);

  // estimate --method model-free runs the detector and the network over the recording.
  const fs::path seq = Data() / "seq_1";
  const CliResult e = RunCli("estimate " + seq.string() + " --method model-free --model " +
                             model.string() + " --detector-model " + detector.string() + " --json");
  ASSERT_EQ(e.status, 0) << e.out;
  const json ej = Json(e);
  EXPECT_EQ(ej["frames"], 180);
  EXPECT_TRUE(ej["rmse_ml"].is_number());
  EXPECT_TRUE(ej["rmse_vs_truth_ml"].is_number());
  EXPECT_TRUE(fs::exists(seq / "estimates" / "tiny-mf.csv"));
  EXPECT_EQ(fs::path(ej.value("detector_model", "")).filename(), "tiny-det");
  // Without --detector-model, the detector the network was trained on (beside it here).
  const CliResult trained = RunCli("estimate " + seq.string() + " --method model-free --model " +
                                   model.string() + " --json");
  ASSERT_EQ(trained.status, 0) << trained.out;
  EXPECT_EQ(fs::path(Json(trained).value("detector_model", "")), Root() / "tiny-det");
  EXPECT_EQ(Json(trained)["rmse_ml"], ej["rmse_ml"]);
  // model-based-detector's one network is its detector, named by --model or --detector-model
  // alike; two different ones are refused before anything runs.
  const CliResult mbd =
      RunCli("estimate " + seq.string() + " --method model-based-detector --detector-model " +
             detector.string() + " --json");
  ASSERT_EQ(mbd.status, 0) << mbd.out;
  EXPECT_EQ(Json(mbd)["frames"], 180);
  EXPECT_EQ(RunCli("estimate " + seq.string() + " --method model-based-detector --model " +
                   detector.string() + " --detector-model " + (Root() / "tiny-lstm").string())
                .status,
            3);

  // evaluate: the RMSE bars beside the model-based estimator's.
  const fs::path eval_dir = Root() / "eval-volume";
  const CliResult ev =
      RunCli("evaluate " + Data().string() + " --methods model-based-thermal," + model.string() +
             " --detector-model " + detector.string() + " --out " + eval_dir.string() + " --json");
  ASSERT_EQ(ev.status, 0) << ev.out;
  const json evj = Json(ev);
  EXPECT_TRUE(evj["methods"][model.string()]["overall"]["rmse_ml"].is_number()) << evj.dump();
  EXPECT_TRUE(evj["methods"]["model-based-thermal"]["overall"]["rmse_ml"].is_number());
  EXPECT_TRUE(fs::exists(eval_dir / "rmse.png"));

  // The closed loop on it: no thermal labels are made, the estimates are the model-free ones.
  const fs::path pour = Root() / "pour-model-free";
  const std::string model_free_pour =
      "pour --backend sim --container tan_mug --target-ml 100 --initial-ml 350 --seed 2 "
      "--estimator model-free --detector cnn --model " +
      model.string() + " --detector-model " + detector.string() + " --fault-frames-stop-s 3 --json";
  const CliResult p = RunCli(model_free_pour + " --out " + pour.string());
  ASSERT_EQ(p.status, 0) << p.out;
  const json pj = Json(p);
  EXPECT_TRUE(pj["error"].get<std::string>().empty()) << pj.dump();
  EXPECT_TRUE(pj["safety_stop"].get<bool>()) << pj.dump();
  EXPECT_TRUE(fs::exists(pour / "estimates" / "model-free-live.csv"));
  EXPECT_FALSE(fs::exists(pour / "labels"));
  {  // found without the target's mesh: the model-free estimator reads only where it is
    std::ifstream in(pour / "meta.json");
    const json producer = json::parse(in)["producer"];
    EXPECT_THAT(producer["located"].get<std::string>(), ::testing::HasSubstr("without a mesh"));
    // A colour estimator pours with the stall rule on by default (engine::DefaultNoProgressS),
    // and a model-free one in the simulator with its cup's outflow prior, over 100 bins.
    EXPECT_EQ(producer["no_progress_s"].get<double>(), 2.0);
    EXPECT_EQ(fs::path(producer["outflow"].get<std::string>()).filename(), "outflow.json");
    EXPECT_EQ(producer["bins"].get<int>(), 100);
  }
  // Replayed, it runs with the prior, the scale and the bins the pour ran with.
  const CliResult replay =
      RunCli("estimate " + pour.string() + " --method model-free --model " + model.string() +
             " --detector-model " + detector.string() + " --json");
  ASSERT_EQ(replay.status, 0) << replay.out;
  EXPECT_EQ(fs::path(Json(replay)["outflow"].get<std::string>()).filename(), "outflow.json");
  EXPECT_EQ(Json(replay)["bins"], 100);
  EXPECT_EQ(Json(replay)["likelihood_scale"], 0.2);
  // The same pour on a colour-only rig (--no-thermal): no thermal camera is rendered or recorded,
  // and the estimates are the same frame for frame, since the detector and the network see the
  // same colour and depth.
  const fs::path colour = Root() / "pour-model-free-no-thermal";
  const CliResult c = RunCli(model_free_pour + " --no-thermal --out " + colour.string());
  ASSERT_EQ(c.status, 0) << c.out;
  EXPECT_TRUE(Json(c)["safety_stop"].get<bool>());
  EXPECT_FALSE(fs::exists(colour / "thermal"));
  std::ifstream meta_in(colour / "meta.json");
  EXPECT_FALSE(json::parse(meta_in)["cameras"].contains("thermal"));
  auto text = [](const fs::path& f) {
    std::ifstream in(f);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const std::string live = text(pour / "estimates" / "model-free-live.csv");
  EXPECT_GT(std::count(live.begin(), live.end(), '\n'), 30);
  EXPECT_EQ(text(colour / "estimates" / "model-free-live.csv"), live);
  EXPECT_EQ(RunCli("dataset check " + colour.string()).status, 0);
  // The thermal estimator cannot pour on it: refused before the pour, saying why.
  const CliResult thermal = RunCli(
      "pour --backend sim --container tan_mug --target-ml 100 --initial-ml 350 --no-thermal "
      "--out " +
      (Root() / "refused-thermal").string() + " --json");
  EXPECT_EQ(thermal.status, 3) << thermal.out;
  EXPECT_THAT(thermal.out, ::testing::HasSubstr("has no thermal camera"));
  // A detector's directory is not a volume network: refused before the pour, by name.
  const CliResult bad = RunCli(
      "pour --backend sim --container tan_mug --target-ml 100 --initial-ml 350 "
      "--estimator model-free --detector cnn --model " +
      detector.string() + " --detector-model " + detector.string() + " --out " +
      (Root() / "refused-volume").string() + " --json");
  EXPECT_EQ(bad.status, 3) << bad.out;
}

// libtorch lives in a plugin that only a command running a network loads (the dynamic loader's
// own account, LD_DEBUG=files, says which libraries a process opened); a plugin that is not
// there is an error naming the file, not a crash.
TEST(NetworkPlugin, OnlyACommandThatRunsANetworkLoadsLibtorch) {
  TempDir dir;
  const fs::path seq = dir / "seq";
  RecordPour(seq, "tan_mug", 350, 0.5, 3);
  const std::string estimate = "estimate " + seq.string() + " --method model-free --json";
  {
    const testing::ScopedEnv debug("LD_DEBUG", "files");
    const CliResult geometry =
        RunCli("geometry fill --container tan_mug --volume-ml 200 --json 2>&1 | cat");
    EXPECT_THAT(geometry.out, ::testing::HasSubstr("\"height_m\""));
    EXPECT_THAT(geometry.out, ::testing::HasSubstr("libopencv_core"));  // the account is there
    EXPECT_THAT(geometry.out, ::testing::Not(::testing::HasSubstr("libtorch_cpu")));
    EXPECT_THAT(geometry.out, ::testing::Not(::testing::HasSubstr("libdecant_learning_torch")));
    const CliResult network = RunCli(estimate + " 2>&1 | cat");
    EXPECT_THAT(network.out, ::testing::HasSubstr("\"rmse_vs_truth_ml\""));
    EXPECT_THAT(network.out, ::testing::HasSubstr("libdecant_learning_torch.so"));
    EXPECT_THAT(network.out, ::testing::HasSubstr("libtorch_cpu"));
  }
  const CliResult network = RunCli(estimate);
  ASSERT_EQ(network.status, 0) << network.out;
  EXPECT_GT(Json(network)["frames"].get<int>(), 10);
  // A plugin that is not there, is not a library, or is another library, refused by name.
  std::ofstream(dir / "not-a-library.so") << "not an ELF file";
  const std::pair<std::string, std::string> refusals[] = {
      {(dir / "no-such-plugin.so").string(), "no-such-plugin.so' is not there"},
      {(dir / "not-a-library.so").string(), "not-a-library.so' could not be loaded: "},
      {OTHER_LIBRARY_PATH, "has no decant_learning_torch_backend"}};
  for (const auto& [plugin, message] : refusals) {
    SCOPED_TRACE(plugin);
    const testing::ScopedEnv env("DECANT_LEARNING_PLUGIN", plugin.c_str());
    EXPECT_THAT(RunCli(estimate + " 2>&1 | cat").out, ::testing::HasSubstr(message));
    EXPECT_EQ(RunCli(estimate).status, 3);
  }
  const testing::ScopedEnv missing("DECANT_LEARNING_PLUGIN", (dir / "no-such-plugin.so").c_str());
  // The thermal estimator needs no network, and no plugin.
  EXPECT_EQ(RunCli("estimate " + seq.string() + " --method model-based-thermal --json").status, 0);
}

}  // namespace
}  // namespace decant::testing
