// decant-cli pour and bench: the JSON contract, a fault through the command line, a recording
// that survives its process being killed, and the latency figures.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "decant/dataset/sequence.h"
#include "support/cli_runner.h"
#include "support/csv_table.h"
#include "support/test_support.h"

namespace decant {
namespace {

using testing::RunCli;
namespace fs = std::filesystem;

// A transition in which the volume never changes: 20 bins over 0-400 ml, each row all on its
// diagonal.
std::string FrozenTransition() {
  nlohmann::json p = nlohmann::json::array();
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j)
      p.push_back(i == j ? 1.0 : 0.0);
  return nlohmann::json{{"format_version", 1},
                        {"bins", {{"min_ml", 0.0}, {"max_ml", 400.0}, {"count", 20}}},
                        {"provenance", "frozen"},
                        {"p", p}}
      .dump();
}

TEST(PourCli, ReportsThePourAndStopsSafelyWhenTheCamerasFallSilent) {
  testing::TempDir tmp;
  // --transition reaches the filter (its estimate then cannot move) and the recording names it;
  // the supervisor stops the pour all the same.
  testing::WriteText(tmp / "frozen.json", FrozenTransition());
  const auto r = RunCli(
      "pour --backend sim --container small_bowl --target-ml 250 --initial-ml 400 "
      "--seed 5 --fault-frames-stop-s 5 --transition " +
      (tmp / "frozen.json").string() + " --out " + (tmp / "pour").string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  {
    const auto estimates =
        testing::CsvTable::Read(tmp / "pour" / "control.csv").Numbers("filter_ml");
    ASSERT_GT(estimates.size(), 60u);
    const auto [lo, hi] = std::minmax_element(estimates.begin(), estimates.end());
    EXPECT_EQ(*lo, *hi) << "the estimate moved under a transition that forbids it";
    EXPECT_EQ(dataset::SequenceReader(tmp / "pour").meta().producer["transition"],
              (tmp / "frozen.json").string());
  }
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"target_ml", "actual_ml", "error_ml", "spilled_ml", "duration_s",
                          "max_tilt_deg", "stop_reason", "stop_cause", "sequence"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_THAT(j["stop_reason"].get<std::string>(), ::testing::HasSubstr("frames stopped"));
  EXPECT_EQ(j["stop_cause"], "safety");
  EXPECT_TRUE(j["safety_stop"].get<bool>());
  EXPECT_NEAR(j["error_ml"].get<double>(), j["actual_ml"].get<double>() - 250.0, 1e-9);
  EXPECT_LT(j["actual_ml"].get<double>(), 200.0);
  EXPECT_GT(j["max_tilt_deg"].get<double>(), 70.0);
  EXPECT_TRUE(dataset::CheckSequence(tmp / "pour").ok());
  // The error budget of a pour the supervisor stopped: at the stall, the parts still sum to it.
  const auto& b = j["budget"];
  ASSERT_TRUE(b.is_object()) << j.dump(1);
  double sum = 0.0;
  for (const char* part : {"estimate_bias_ml", "stop_rule_ml", "in_air_ml", "turning_upright_ml",
                           "dripped_after_ml", "spilled_ml"})
    sum += b.at(part).get<double>();
  EXPECT_NEAR(sum, j["error_ml"].get<double>(), 1e-6);
  EXPECT_NEAR(b["error_ml"].get<double>(), j["error_ml"].get<double>(), 1e-9);
  EXPECT_THAT(b["stop_reason"].get<std::string>(), ::testing::HasSubstr("frames stopped"));
  EXPECT_GT(b["stop_time_s"].get<double>(), 5.0);
  EXPECT_LT(b["stop_time_s"].get<double>(), 9.0);
  EXPECT_GT(b["upright_time_s"].get<double>(), b["stop_time_s"].get<double>());
}

// Pours back to back in one engine, the source refilled between them: every pour reaches its
// target, and the open files after the last are those after the first (bench soak --pours 100
// is the long run; README).
TEST(BenchCli, SoakPoursInOneEngineAndLeavesNoFileOpen) {
  testing::TempDir tmp;
  const auto r = RunCli(
      "bench soak --pours 2 --container tan_mug --initial-ml 350 --target-ml 120 "
      "--seed 4 --out " +
      (tmp / "soak").string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["pours"], 2);
  EXPECT_EQ(j["target_reached"], 2) << j.dump(1);
  EXPECT_EQ(j["open_fds_last"], j["open_fds_first"]) << j.dump(1);
  EXPECT_LT(j["mean_abs_error_ml"].get<double>(), 30.0) << j.dump(1);
  EXPECT_GT(j["rss_mb_first"].get<double>(), 10.0);
  // The heap in use is measured (the simulated rig and the engine hold more than 10 MB of it).
  EXPECT_GT(j["heap_in_use_mb_first"].get<double>(), 10.0);
  EXPECT_GT(j["heap_in_use_mb_last"].get<double>(), 10.0);
  ASSERT_EQ(j["per_pour"].size(), 2u);
  for (const auto& p : j["per_pour"])
    EXPECT_TRUE(p["error_ml"].is_number()) << p.dump();
  EXPECT_TRUE(fs::exists(tmp / "soak" / "soak.json"));
  // Each pour was recorded on its own, starting from an empty target.
  for (const char* pour : {"pour_000", "pour_001"})
    EXPECT_TRUE(fs::exists(tmp / "soak" / pour / "control.csv")) << pour;
}

// One pour of the paper's protocol: its budget in the JSON, per container and in budget.png; a
// stop model trained on it; and that model refused for a configuration it was not fitted for.
TEST(BenchCli, PoursReportTheirBudgetAndTrainAStopModel) {
  testing::TempDir tmp;
  const std::string dir = (tmp / "bench").string();
  const auto r = RunCli(
      "bench pours --protocol paper --seed 3 --containers tan_mug "
      "--pours-per-container 1 --out " +
      dir + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["pours"].size(), 1u);
  // The thermal estimator pours as the paper's loop did: no stall rule unless asked for.
  EXPECT_EQ(j["no_progress_s"].get<double>(), 0.0);
  EXPECT_EQ(RunCli("bench pours --protocol paper --seed 3 --no-progress-s -1").status, 2);
  const auto& pour = j["pours"][0];
  const auto& b = pour["budget"];
  ASSERT_TRUE(b.is_object()) << pour.dump(1);
  double sum = 0.0;
  for (const char* part : {"estimate_bias_ml", "stop_rule_ml", "in_air_ml", "turning_upright_ml",
                           "dripped_after_ml", "spilled_ml"}) {
    sum += b.at(part).get<double>();
    EXPECT_NEAR(j["per_container"]["tan_mug"]["budget"][part].get<double>(), b[part].get<double>(),
                1e-9);
    EXPECT_NEAR(j["budget"][part].get<double>(), b[part].get<double>(), 1e-9);
  }
  EXPECT_NEAR(sum, pour["error_ml"].get<double>(), 1e-6);
  EXPECT_GT(fs::file_size(fs::path(dir) / "budget.png"), 1000u);
  ASSERT_TRUE(fs::exists(fs::path(dir) / "bench.json"));

  const std::string stop = (tmp / "stop.json").string();
  const auto t = RunCli("train-stop " + dir + " --out " + stop + " --json");
  ASSERT_EQ(t.status, 0) << t.out;
  const auto m = nlohmann::json::parse(t.out);
  // One pour: a flat line through its error.
  EXPECT_NEAR(m["all"]["offset_ml"].get<double>(), pour["error_ml"].get<double>(), 1e-9);
  EXPECT_EQ(m["all"]["per_ml"].get<double>(), 0.0);
  EXPECT_NEAR(m["per_container"]["tan_mug"]["offset_ml"].get<double>(),
              pour["error_ml"].get<double>(), 1e-9);
  EXPECT_EQ(m["bins"], 20);
  // Fitted on the thermal labels' pours (which use no network): refused for a model-free pour
  // (with the model's 20 bins, so that the estimator is what differs: the default model-free pour
  // in the simulator has 100, which is refused first).
  EXPECT_EQ(j["networks"], "");
  EXPECT_EQ(m["estimator"], "model-based-thermal");
  EXPECT_EQ(m["networks"], "");
  const auto model_free = RunCli(
      "pour --container tan_mug --target-ml 100 --initial-ml 300 --estimator model-free "
      "--bins 20 --stop-model " +
      stop + " --out " + (tmp / "p").string() + " 2>&1 | cat");
  EXPECT_THAT(model_free.out, ::testing::HasSubstr("fitted on pours of the model-based-thermal "
                                                   "estimator; this pour uses the model-free "
                                                   "(mf-det-ft4 on detector-lstm-ft4) estimator"));
  EXPECT_FALSE(fs::exists(tmp / "p" / "meta.json"));
  // Fitted with 20 bins: a pour with 40 is refused before it starts, with the reason.
  const auto refused = RunCli(
      "pour --container tan_mug --target-ml 100 --initial-ml 300 --bins 40 "
      "--stop-model " +
      stop + " --out " + (tmp / "p").string());
  EXPECT_EQ(refused.status, 3);
  EXPECT_FALSE(fs::exists(tmp / "p" / "meta.json"));
  // Fitted on the bin-stepped estimate: refused for a pour that reads between the steps.
  EXPECT_EQ(m["interpolate_steps"], false);
  const auto between = RunCli(
      "pour --container tan_mug --target-ml 100 --initial-ml 300 --interpolate-steps "
      "--stop-model " +
      stop + " --out " + (tmp / "p").string() + " 2>&1 | cat");  // the refusal is on stderr
  EXPECT_THAT(between.out, ::testing::HasSubstr("with 20 bins; this pour uses"));
  EXPECT_THAT(between.out, ::testing::HasSubstr("20 bins read between steps"));
  EXPECT_FALSE(fs::exists(tmp / "p" / "meta.json"));
  // Fitted under the predictive controller's lead (here bench.json says so by hand): the model
  // says the lead, a pour with another lead is refused naming both, and pours of two leads do
  // not make one model. A predictive bench from before --lead-s ran at the default lead.
  const nlohmann::json paper = nlohmann::json::parse(std::ifstream(fs::path(dir) / "bench.json"));
  const auto bench_as = [&](const std::string& name, const nlohmann::json& lead) {
    nlohmann::json b = paper;
    b["controller"] = "predictive";
    if (!lead.is_null()) b["lead_s"] = lead;
    fs::create_directories(tmp / name);
    std::ofstream(tmp / name / "bench.json") << b.dump();
    return (tmp / name).string();
  };
  const std::string led = bench_as("led", 0.7), unled = bench_as("unled", nullptr);
  const std::string led_stop = (tmp / "led.json").string();
  const auto fitted = RunCli("train-stop " + led + " --out " + led_stop + " --json");
  ASSERT_EQ(fitted.status, 0) << fitted.out;
  EXPECT_EQ(nlohmann::json::parse(fitted.out)["lead_s"], 0.7);
  const auto other_lead = RunCli(
      "pour --container tan_mug --target-ml 100 --initial-ml 300 --controller predictive "
      "--stop-model " +
      led_stop + " --out " + (tmp / "p").string() + " 2>&1 | cat");
  EXPECT_THAT(other_lead.out, ::testing::HasSubstr("fitted on pours with a lead of 0.7 s; this "
                                                   "pour has a lead of 1.1 s"));
  EXPECT_FALSE(fs::exists(tmp / "p" / "meta.json"));
  const auto unled_fit =
      RunCli("train-stop " + unled + " --out " + (tmp / "u.json").string() + " --json");
  ASSERT_EQ(unled_fit.status, 0) << unled_fit.out;
  EXPECT_EQ(nlohmann::json::parse(unled_fit.out)["lead_s"], 1.1);
  const auto mixed = RunCli("train-stop " + led + " " + unled + " --out " +
                            (tmp / "m.json").string() + " 2>&1 | cat");
  EXPECT_THAT(mixed.out, ::testing::HasSubstr("pours of another configuration (predictive (lead "
                                              "1.1 s)"));
  EXPECT_THAT(mixed.out, ::testing::HasSubstr("than the first folder's (predictive (lead 0.7 s)"));
  EXPECT_FALSE(fs::exists(tmp / "m.json"));
  EXPECT_EQ(
      RunCli("train-stop " + led + " " + unled + " --out " + (tmp / "m.json").string()).status, 3);
  // A lead outside 0..10 s in a bench.json is refused, not fitted into a model nothing can read.
  const std::string far = bench_as("far", 12.0);
  EXPECT_EQ(RunCli("train-stop " + far + " --out " + (tmp / "far.json").string()).status, 3);
  EXPECT_FALSE(fs::exists(tmp / "far.json"));
  // Pours that already used a stop model are no training data for one.
  nlohmann::json used = nlohmann::json::parse(std::ifstream(fs::path(dir) / "bench.json"));
  used["stop_model"] = stop;
  std::ofstream(fs::path(dir) / "bench.json") << used.dump();
  EXPECT_EQ(RunCli("train-stop " + dir + " --out " + stop).status, 3);
}

// With 20 bins a target half way through a bin (150 ml: the bin 140-160) is where the stepped
// estimate stops short: it reads 150 as soon as the filter steps onto the bin, with about 140 ml
// poured. Read between the steps, the same pour goes on for the bin's second half.
TEST(PourCli, ReadBetweenTheStepsAMidBinTargetIsNotCutShort) {
  testing::TempDir tmp;
  const auto pour = [&](const std::string& name, const std::string& options) {
    const auto r = RunCli("pour --container tan_mug --target-ml 150 --initial-ml 350 --seed 4 " +
                          options + " --out " + (tmp / name).string() + " --json");
    EXPECT_EQ(r.status, 0) << r.out;
    return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
  };
  const nlohmann::json stepped = pour("stepped", "");
  const nlohmann::json between = pour("between", "--interpolate-steps");
  ASSERT_FALSE(stepped.is_null() || between.is_null());
  EXPECT_EQ(stepped["stop_reason"], "target reached");
  EXPECT_EQ(between["stop_reason"], "target reached");
  // Measured: 137.3 and 143.9 ml; the estimate's lead at the stop -15.1 and -7.8 ml.
  EXPECT_GT(between["actual_ml"].get<double>(), stepped["actual_ml"].get<double>() + 3.0);
  EXPECT_LT(std::abs(between["budget"]["estimate_bias_ml"].get<double>()),
            std::abs(stepped["budget"]["estimate_bias_ml"].get<double>()) - 4.0);
  const dataset::SequenceReader reader(tmp / "between");
  EXPECT_EQ(reader.meta().producer.value("interpolate_steps", false), true);
  // control.csv: what the controller was given (estimate_ml) beside the filter's mean
  // (filter_ml). On the filter's plateaus the first moves on; it never passes the next bin edge.
  const testing::CsvTable control = testing::CsvTable::Read(tmp / "between" / "control.csv");
  ASSERT_TRUE(control.Has("estimate_ml"));
  ASSERT_TRUE(control.Has("filter_ml"));
  int moved_on = 0, rows = 0;
  for (std::size_t r = 0; r < control.size(); ++r) {
    if (control.At(r, "phase") != "pouring") continue;
    const double given = control.Number(r, "estimate_ml"), filter = control.Number(r, "filter_ml");
    ++rows;
    if (std::abs(given - filter) > 2.0) ++moved_on;
    EXPECT_LT(given, 20.0 * std::floor(filter / 20.0) + 20.0) << "row " << r;  // the next edge up
  }
  EXPECT_GT(rows, 100);
  EXPECT_GT(moved_on, rows / 4);
}

TEST(PourCli, RefusesImpossiblePours) {
  testing::TempDir tmp;
  EXPECT_EQ(RunCli("pour --container tan_mug --target-ml 400 --initial-ml 300 --out " +
                   (tmp / "p").string())
                .status,
            3);
  EXPECT_EQ(RunCli("pour --container no_such --target-ml 100 --initial-ml 300").status, 3);
  // A transition that is not there, or not one, is refused before the pour starts.
  const auto missing = RunCli(
      "pour --container tan_mug --target-ml 100 --initial-ml 300 --json "
      "--transition " +
      (tmp / "none.json").string() + " --out " + (tmp / "q").string());
  EXPECT_EQ(missing.status, 3) << missing.out;
  EXPECT_NE(missing.out.find("transition"), std::string::npos) << missing.out;
  testing::WriteText(tmp / "bad.json", R"({"format_version": 1, "p": [1]})");
  EXPECT_EQ(RunCli("pour --container tan_mug --target-ml 100 --initial-ml 300 --transition " +
                   (tmp / "bad.json").string() + " --out " + (tmp / "q").string())
                .status,
            3);
  EXPECT_FALSE(fs::exists(tmp / "q" / "control.csv"));
  EXPECT_EQ(
      RunCli("pour --container tan_mug --target-ml 100 --initial-ml 300 --controller pid").status,
      2);
  // A lead is the predictive controller's: the paper's stops at the estimate itself.
  const auto lead = RunCli(
      "pour --container tan_mug --target-ml 100 --initial-ml 300 --lead-s 2 "
      "--json --out " +
      (tmp / "r").string());
  EXPECT_EQ(lead.status, 3) << lead.out;
  EXPECT_NE(lead.out.find("--controller predictive"), std::string::npos) << lead.out;
  EXPECT_FALSE(fs::exists(tmp / "r"));
}

TEST(PourCli, AKilledPourLeavesAReadableRecording) {
  testing::TempDir tmp;
  const std::string out = (tmp / "pour").string();
  const pid_t pid = fork();
  if (pid == 0) {
    execl(DECANT_CLI_PATH, DECANT_CLI_PATH, "pour", "--container", "tan_mug", "--target-ml", "200",
          "--initial-ml", "350", "--seed", "2", "--out", out.c_str(), "--json",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it mid-pour, once frames are being written.
  for (int i = 0; i < 600; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (std::filesystem::exists(tmp / "pour" / "frames.csv") &&
        std::filesystem::file_size(tmp / "pour" / "frames.csv") > 4000)
      break;
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  const auto report = dataset::CheckSequence(tmp / "pour");
  EXPECT_TRUE(report.ok()) << (report.problems.empty() ? "" : report.problems.front());
  const dataset::SequenceReader reader(tmp / "pour");
  EXPECT_GT(reader.frame_count(), 10);
  EXPECT_TRUE(std::filesystem::exists(tmp / "pour" / "control.csv"));
}

TEST(BenchCli, LatencyReportsPercentilesAndStages) {
  const auto r = RunCli("bench latency --frames 60 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GE(j["frames"].get<int>(), 60);
  EXPECT_GT(j["fps"].get<double>(), 0.0);
  EXPECT_GE(j["p99_ms"].get<double>(), j["p50_ms"].get<double>());
  for (const char* stage : {"detect", "observe_and_filter", "safety_and_control", "command"})
    EXPECT_TRUE(j["stages"].contains(stage)) << stage;
  EXPECT_GT(j["stages"]["locate_once_ms"].get<double>(), 0.0);
}

}  // namespace
}  // namespace decant
