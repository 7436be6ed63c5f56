#include <gtest/gtest.h>

#include "jolt/config/config.h"

namespace jolt::config {
namespace {

// Runs `body`, expects a ConfigError containing every one of `fragments`.
template <class Body>
void expectError(Body body, std::initializer_list<const char*> fragments) {
  try {
    body();
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    for (const char* fragment : fragments) {
      EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos)
          << "'" << fragment << "' not in: " << error.what();
    }
  }
}

const char* kText = R"(
controller:
  rate_hz: 1000
  gains: [1.0, 2.0, 3.0]
  mode: torque
  name: arm
  bad_rate: -5
  nan_rate: .nan
)";

TEST(Config, ReadsValuesAndDefaults) {
  const Node root = loadString(kText, "demo.yaml");
  const Node controller = root["controller"];
  EXPECT_EQ(controller.get<int>("rate_hz"), 1000);
  EXPECT_EQ(controller.getVector("gains", 3), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(controller.get<std::string>("missing", "fallback"), "fallback");
  EXPECT_EQ(controller.get<std::string>("mode"), "torque");
  EXPECT_EQ(root["absent"].get<double>("x", 4.0), 4.0);
}

TEST(Config, ErrorsNameFileKeyAndValue) {
  const Node controller = loadString(kText, "demo.yaml")["controller"];
  expectError([&] { controller["bad_rate"].fail("too low"); },
              {"demo.yaml", "controller.bad_rate", "too low"});
  expectError([&] { loadString("v: [1, .nan]\n", "n.yaml").getVector("v"); },
              {"n.yaml", "v[1]", ".nan"});
  expectError([&] { controller.get<double>("absent_key"); }, {"controller", "absent_key"});
  expectError([&] { controller.get<double>("name"); }, {"controller.name", "arm"});
  expectError([&] { controller.getVector("gains", 7); }, {"controller.gains", "7", "3"});
  expectError([&] { controller["gains"].get<double>("x"); },
              {"controller.gains", "expected a map"});
}

TEST(Config, SyntaxErrorsGiveTheLine) {
  expectError([] { loadString("a: [1, 2\nb: 3\n", "broken.yaml"); },
              {"broken.yaml", "syntax error", "line"});
  expectError([] { loadFile("/nonexistent/jolt.yaml"); },
              {"/nonexistent/jolt.yaml", "cannot open"});
}

}  // namespace
}  // namespace jolt::config
