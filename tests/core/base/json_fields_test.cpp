// Typed reads of hand-written JSON: each refusal names the file, the field's full path and what
// was expected; fallbacks apply to absent (or null) fields only, never to a field of the wrong
// type. (Integers that do not fit are in hostile_input_test.)
#include "decant/base/json_fields.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant {
namespace {

using nlohmann::json;

const json kDoc = json::parse(R"({
  "name": "tan mug", "count": 3, "ratio": 0.25, "flag": true, "none": null,
  "seed": 18446744073709551615, "xyz": [1, 2.5, -3],
  "profile": {"segments": "many", "inner": {"depth": 2}}
})");

TEST(JsonFields, ReadsEachTypeAndItsFallback) {
  const JsonFields f(kDoc, "container definition 'x/container.json'");
  EXPECT_EQ(f.String("name"), "tan mug");
  EXPECT_EQ(f.Integer("count"), 3);
  EXPECT_DOUBLE_EQ(f.Number("ratio"), 0.25);
  EXPECT_DOUBLE_EQ(f.Number("count"), 3.0);  // an integer is a number
  EXPECT_TRUE(f.Boolean("flag", false));
  EXPECT_EQ(f.Unsigned64("seed"), UINT64_MAX);
  EXPECT_EQ(f.Numbers<3>("xyz"), (std::array<double, 3>{1.0, 2.5, -3.0}));
  EXPECT_EQ(f.Object("profile").Object("inner").Integer("depth"), 2);
  // Absent or null: the fallback.
  EXPECT_EQ(f.String("missing", "dflt"), "dflt");
  EXPECT_EQ(f.String("none", "dflt"), "dflt");
  EXPECT_EQ(f.Integer("missing", -7), -7);
  EXPECT_DOUBLE_EQ(f.Number("none", 1.5), 1.5);
  EXPECT_FALSE(f.Boolean("missing", false));
  EXPECT_FALSE(f.Has("none"));
  EXPECT_TRUE(f.Has("flag"));
  EXPECT_TRUE(f.Raw("missing").is_null());
  EXPECT_EQ(f.what(), "container definition 'x/container.json'");
}

TEST(JsonFields, NamesTheFileTheFieldPathAndWhatWasExpected) {
  const JsonFields f(kDoc, "container definition 'x/container.json'");
  // The header's own example, whole.
  try {
    (void)f.Object("profile").Integer("segments");
    ADD_FAILURE() << "a string read as an integer";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "container definition 'x/container.json': field 'profile.segments': expected an "
                 "integer");
  }
  EXPECT_THROW_WITH(f.String("count"), InputError, "field 'count'", "a string");
  EXPECT_THROW_WITH(f.String("missing"), InputError, "field 'missing'", "a string");
  EXPECT_THROW_WITH(f.Number("name"), InputError, "field 'name'", "a number");
  EXPECT_THROW_WITH(f.Integer("ratio"), InputError, "field 'ratio'", "an integer");
  EXPECT_THROW_WITH(f.Boolean("count", true), InputError, "field 'count'", "true or false");
  EXPECT_EQ(f.Unsigned64("count"), 3u);
  EXPECT_THROW_WITH(f.Unsigned64("name"), InputError, "field 'name'", "an integer in [0, ");
  EXPECT_THROW_WITH(f.Unsigned64("ratio"), InputError, "field 'ratio'");
  EXPECT_THROW_WITH(f.Numbers<2>("xyz"), InputError, "field 'xyz'", "an array of 2 numbers");
  EXPECT_THROW_WITH(f.Numbers<3>("name"), InputError, "field 'name'", "an array of 3 numbers");
  EXPECT_THROW_WITH(f.Object("name"), InputError, "field 'name'", "an object");
  EXPECT_THROW_WITH(f.Object("missing"), InputError, "field 'missing'", "an object");
  EXPECT_THROW_WITH(f.Object("profile").Object("inner").String("depth"), InputError,
                    "field 'profile.inner.depth'");
  // A fallback is for an absent field, never for one of the wrong type.
  EXPECT_THROW_WITH(f.String("count", "dflt"), InputError, "field 'count'");
  EXPECT_THROW_WITH(f.Integer("name", 1), InputError, "field 'name'");
  EXPECT_THROW_WITH(f.Number("flag", 1.0), InputError, "field 'flag'");
}

TEST(JsonFields, RefusesWhatIsNotAnObjectAndNumbersThatAreNotFinite) {
  EXPECT_THROW_WITH(JsonFields(json::array(), "meta 'a.json'"), InputError, "meta 'a.json'",
                    "'(top level)'", "an object");
  EXPECT_THROW_WITH(JsonFields(json(3), "meta 'a.json'", "cameras.rgb"), InputError,
                    "'cameras.rgb'", "an object");
  // JSON has no NaN, but a number a caller put there may be one; and [1, "2", 3] is no vector.
  const json odd = {{"x", std::numeric_limits<double>::infinity()},
                    {"v", json::array({1, "2", 3})},
                    {"w", json::array({1, std::nan(""), 3})}};
  const JsonFields f(odd, "t");
  EXPECT_THROW_WITH(f.Number("x"), InputError, "field 'x'", "a finite number");
  EXPECT_THROW_WITH(f.Numbers<3>("v"), InputError, "field 'v'", "3 finite numbers");
  EXPECT_THROW_WITH(f.Numbers<3>("w"), InputError, "field 'w'", "3 finite numbers");
}

TEST(CheckedInt, TakesItsBoundsInclusivelyAndQuotesWhatItGot) {
  EXPECT_EQ(CheckedInt(json(2), "m", "classes", 2, 1000), 2);
  EXPECT_EQ(CheckedInt(json(1000), "m", "classes", 2, 1000), 1000);
  EXPECT_EQ(CheckedInt(json(-5), "m", "offset"), -5);
  EXPECT_THROW_WITH(CheckedInt(json(1001), "model 'm.json'", "classes", 2, 1000), InputError,
                    "model 'm.json': field 'classes': expected an integer in [2, 1000]; got 1001");
  EXPECT_THROW_WITH(CheckedInt(json(1), "m", "classes", 2, 1000), InputError, "got 1");
  EXPECT_THROW_WITH(CheckedInt(json(2.5), "m", "classes", 2, 1000), InputError, "got 2.5");
  EXPECT_THROW_WITH(CheckedInt(json("3"), "m", "classes"), InputError, "got \"3\"");
}

}  // namespace
}  // namespace decant
