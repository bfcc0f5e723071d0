#include "core/yaml_util.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace occloop {
namespace {

TEST(YamlMap, ReadsTypedValuesAndRejectsUnknownKeys) {
  YamlMap m = YamlMap::LoadString("name: a\nduration_s: 12.5\nego: {speed: 3}\nextra: 1\n", "x.yaml");
  EXPECT_EQ(m.Required<std::string>("name"), "a");
  EXPECT_DOUBLE_EQ(m.Optional<double>("duration_s", 1.0), 12.5);
  YamlMap ego = m.Map("ego");
  EXPECT_EQ(ego.Required<int>("speed"), 3);
  ego.Finish();
  try {
    m.Finish();
    FAIL() << "unknown key accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "x.yaml: extra: unknown key");
  }
}

TEST(YamlMap, WrongTypeNamesFileKeyAndExpectedType) {
  YamlMap m = YamlMap::LoadString("ego: {speed: fast}\n", "s.yaml");
  YamlMap ego = m.Map("ego");
  try {
    ego.Required<double>("speed");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "s.yaml: ego.speed: expected a number, got 'fast'");
  }
}

TEST(YamlMap, MissingRequiredAndMalformed) {
  YamlMap m = YamlMap::LoadString("a: 1\n", "m.yaml");
  EXPECT_THROW(m.Required<std::string>("name"), InputError);
  EXPECT_THROW(YamlMap::LoadString("a: [1, 2\n", "bad.yaml"), InputError);
  EXPECT_THROW(YamlMap::LoadFile("/nonexistent/file.yaml"), InputError);
  YamlMap l = YamlMap::LoadString("xs: [1, 2, x]\n", "l.yaml");
  try {
    l.List<double>("xs");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "l.yaml: xs[2]: expected a number, got 'x'");
  }
}

}  // namespace
}  // namespace occloop

namespace occloop {
namespace {

// Found by fuzz_suite: a key that is itself a list or a mapping.
TEST(YamlMap, AKeyThatIsAListOrAMappingIsAnInputError) {
  for (const char* text : {"[a, b]: 1\n", "{x: 1}: 2\n", "s: {[1]: 2}\n"}) {
    YamlMap m = YamlMap::LoadString(text, "k.yaml");
    try {
      if (m.Has("s")) m.Map("s").Finish();
      m.Finish();
      FAIL() << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("expected plain keys"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace occloop
