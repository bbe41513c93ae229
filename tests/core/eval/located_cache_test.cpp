// The container a sequence's offline commands locate is kept beside it (cache/located.json): read
// back, it is the very result the locator gave; anything it depends on changed, or the file
// damaged, and the container is located afresh.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "decant/eval/pipeline.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace decant::eval {
namespace {

namespace fs = std::filesystem;

// The same result; `read_back`: the one read from the cache, whose timings are the original's too.
void ExpectSame(const perception::LocateResult& a, const perception::LocateResult& b,
                bool read_back = false) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_TRUE(a.X_CR.matrix() == b.X_CR.matrix());  // bit for bit, not nearly
  EXPECT_TRUE(a.X_WR.matrix() == b.X_WR.matrix());
  EXPECT_EQ(a.yaw_rad, b.yaw_rad);
  EXPECT_EQ(a.yaw_ambiguous, b.yaw_ambiguous);
  EXPECT_EQ(a.fit_rmse_m, b.fit_rmse_m);
  EXPECT_EQ(a.cloud_points, b.cloud_points);
  EXPECT_EQ(a.plane_points, b.plane_points);
  EXPECT_EQ(a.cluster_points, b.cluster_points);
  EXPECT_TRUE(a.plane_C == b.plane_C);
  if (read_back) {
    EXPECT_EQ(a.seconds, b.seconds);
    EXPECT_EQ(a.stage_seconds, b.stage_seconds);
  }
  ASSERT_EQ(a.regions.size(), b.regions.size());
  EXPECT_EQ(cv::countNonZero(a.regions != b.regions), 0);
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

void WriteJson(const fs::path& p, const nlohmann::json& j) {
  std::ofstream(p) << j.dump();
}

TEST(LocatedCache, ReadsBackWhatWasLocatedAndLocatesAgainWhenItsKeyChanges) {
  testing::TempDir dir;
  const fs::path seq = dir / "seq";
  testing::RecordPour(seq, "tan_mug", 350, 0.2, 4);
  const fs::path cache = LocatedCachePath(seq);
  ASSERT_FALSE(fs::exists(cache));
  const geometry::Container& mug = testing::BuiltinContainer("tan_mug");

  const SequenceContext located(seq, mug);
  ASSERT_TRUE(located.located().ok()) << located.located().message;
  ASSERT_TRUE(fs::exists(cache));
  ExpectSame(SequenceContext(seq, mug).located(), located.located(), /*read_back=*/true);

  // What is read is the file: a summary changed in it with its key untouched comes back.
  nlohmann::json j = ReadJson(cache);
  j["result"]["message"] = "as the cache says";
  WriteJson(cache, j);
  EXPECT_EQ(SequenceContext(seq, mug).located().message, "as the cache says");

  // Another container is another key: located afresh.
  EXPECT_NE(SequenceContext(seq, testing::BuiltinContainer("redgray_mug")).located().message,
            "as the cache says");

  // So is another locator version, and the file is rewritten.
  j["key"]["locator_version"] = perception::kLocatorVersion + 1;
  WriteJson(cache, j);
  ExpectSame(SequenceContext(seq, mug).located(), located.located());
  EXPECT_EQ(ReadJson(cache)["key"]["locator_version"], perception::kLocatorVersion);

  // And another first depth frame: the cache copied beside another recording is not its own.
  const fs::path seq2 = dir / "seq2";
  testing::RecordPour(seq2, "tan_mug", 350, 0.2, 5);
  j = ReadJson(cache);
  j["result"]["message"] = "as the cache says";
  fs::create_directories(LocatedCachePath(seq2).parent_path());
  WriteJson(LocatedCachePath(seq2), j);
  const SequenceContext second(seq2, mug);
  ASSERT_TRUE(second.located().ok());
  EXPECT_NE(second.located().message, "as the cache says");
  EXPECT_NE(ReadJson(LocatedCachePath(seq2))["key"]["depth_frame_0"], j["key"]["depth_frame_0"]);

  // A damaged file is located afresh, the same as without one, and written whole again.
  std::ofstream(cache) << "{\"format\": \"decant-located-cache\", \"version\": 1, \"key\":";
  ExpectSame(SequenceContext(seq, mug).located(), located.located());
  EXPECT_NO_THROW(ReadJson(cache));
}

}  // namespace
}  // namespace decant::eval
