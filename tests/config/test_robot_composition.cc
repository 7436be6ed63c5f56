// Composed robot profiles (issue 16, jolt/config/robot_composition.h): several robot profiles as
// one flat profile with prefixed names, per-joint values concatenated in part order, collision
// pairs between the robots, and bad compositions named by key and value.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/config/robot_composition.h"

namespace jolt::config {
namespace {

namespace fs = std::filesystem;
using Pairs = std::vector<std::pair<std::string, std::string>>;

template <class Body>
std::string errorOf(Body body) {
  try {
    body();
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

// A two-joint arm: two link capsules, a fixed base capsule, one self-collision pair.
constexpr const char* kArm = R"(name: arm
urdf: arm.urdf
mujoco:
  model: arm.xml
  exclude_contacts: [[world, link1], [link0, link1]]
acceleration_limits: [1, 2]
velocity_limits: [3, 4]
home_q: [0.1, 0.2]
capsules:
  - {name: c1, frame: link1, a: [0, 0, 0], b: [0, 0, 0.1], radius: 0.05}
  - {frame: link2, a: [0, 0, 0], b: [0, 0, 0.1], radius: 0.05}
fixed_capsules:
  - {name: base, frame: link0, a: [0, 0, 0], b: [0, 0, 0.1], radius: 0.05}
self_collision_pairs: [[base, link2]]
)";

constexpr const char* kDuoHead = R"(name: duo
urdf: duo.urdf
mujoco: {model: duo.xml}
)";

class Composition : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jolt_composition_test_" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "robots");
    write("robots/arm.yaml", kArm);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  // The flat profile of robots/duo.yaml = kDuoHead + `rest`, as a scenario's robot: duo.
  Node duo(const std::string& rest) {
    write("robots/duo.yaml", std::string(kDuoHead) + rest);
    return loadFile(write("scenario.yaml", "robot: duo\n"))["robot"];
  }
  std::string duoError(const std::string& rest) {
    return errorOf([&] { duo(rest); });
  }
  static constexpr const char* kTwoArms = R"(compose:
  - {profile: arm, prefix: left_, base: {position: [0, 0.5, 0]}}
  - {profile: arm, prefix: right_, base: {position: [0, -0.5, 0]}}
)";
  fs::path dir_;
};

Pairs pairsOf(const Node& list) {
  Pairs pairs;
  for (size_t i = 0; i < list.size(); ++i) {
    pairs.emplace_back(list[i][0].as<std::string>(), list[i][1].as<std::string>());
  }
  return pairs;
}

TEST_F(Composition, PerJointValuesAreConcatenatedInPartOrder) {
  const Node robot = duo(kTwoArms);
  EXPECT_EQ(robot.get<std::string>("name"), "duo");
  EXPECT_EQ(robot.get<std::string>("urdf"), "duo.urdf");
  EXPECT_EQ(robot.getVector("acceleration_limits"), (std::vector<double>{1, 2, 1, 2}));
  EXPECT_EQ(robot.getVector("velocity_limits"), (std::vector<double>{3, 4, 3, 4}));
  EXPECT_EQ(robot.getVector("home_q"), (std::vector<double>{0.1, 0.2, 0.1, 0.2}));
  EXPECT_FALSE(robot.has("effort_limits")) << "no part gives it";
  EXPECT_FALSE(robot.has(kComposeKey)) << "readers get the flat profile";
}

TEST_F(Composition, NamesArePrefixedExceptMujocosWorld) {
  const Node robot = duo(kTwoArms);
  std::vector<std::string> names, frames;
  for (size_t i = 0; i < robot["capsules"].size(); ++i) {
    names.push_back(robot["capsules"][i].get<std::string>("name"));
    frames.push_back(robot["capsules"][i].get<std::string>("frame"));
  }
  EXPECT_EQ(names, (std::vector<std::string>{"left_c1", "left_link2", "right_c1", "right_link2"}));
  EXPECT_EQ(frames,
            (std::vector<std::string>{"left_link1", "left_link2", "right_link1", "right_link2"}));
  EXPECT_EQ(robot["fixed_capsules"][1].get<std::string>("name"), "right_base");
  EXPECT_EQ(robot["fixed_capsules"][1].get<double>("radius"), 0.05) << "geometry kept";
  EXPECT_EQ(pairsOf(robot["mujoco"]["exclude_contacts"]), (Pairs{{"world", "left_link1"},
                                                                 {"left_link0", "left_link1"},
                                                                 {"world", "right_link1"},
                                                                 {"right_link0", "right_link1"}}));
  EXPECT_EQ(robot["mujoco"].get<std::string>("model"), "duo.xml");
  // Groups default to the prefix without its '_'.
  EXPECT_EQ(robot["joint_groups"].get<std::string>("left"), "left_");
  EXPECT_EQ(robot["joint_groups"].get<std::string>("right"), "right_");
}

TEST_F(Composition, PairsBetweenTheRobotsJoinTheSelfCollisionPairs) {
  const Pairs pairs = pairsOf(duo(kTwoArms)["self_collision_pairs"]);
  // Each part's own pair, prefixed, then every capsule of one against every capsule of the
  // other (3 x 3) except the two fixed bases.
  ASSERT_EQ(pairs.size(), 2u + 3 * 3 - 1);
  EXPECT_EQ(pairs[0], (std::pair<std::string, std::string>{"left_base", "left_link2"}));
  EXPECT_EQ(pairs[1], (std::pair<std::string, std::string>{"right_base", "right_link2"}));
  const std::set<std::pair<std::string, std::string>> cross(pairs.begin() + 2, pairs.end());
  EXPECT_TRUE(cross.count({"left_c1", "right_c1"}));
  EXPECT_TRUE(cross.count({"left_base", "right_link2"}));
  EXPECT_TRUE(cross.count({"left_link2", "right_base"}));
  EXPECT_FALSE(cross.count({"left_base", "right_base"})) << "two bases never move";
}

TEST_F(Composition, CrossCollisionNarrowsThePairsAndOwnPairsAreAppended) {
  const Pairs pairs = pairsOf(duo(R"(self_collision_pairs: [[left_c1, right_link2]]
compose:
  - {profile: arm, prefix: left_, group: left_arm, cross_collision: [c1]}
  - {profile: arm, prefix: right_, group: right_arm, cross_collision: [c1, base]}
)")["self_collision_pairs"]);
  EXPECT_EQ(pairs, (Pairs{{"left_base", "left_link2"},
                          {"right_base", "right_link2"},
                          {"left_c1", "right_c1"},
                          {"left_c1", "right_base"},
                          {"left_c1", "right_link2"}}));
}

TEST_F(Composition, ExplicitGroupsAndInlineCompositeInAScenario) {
  // `robot:` written in the scenario itself: the parts are found in robots/ next to it.
  const Node robot = loadFile(write("inline.yaml", R"(robot:
  name: duo
  urdf: duo.urdf
  mujoco: {model: duo.xml}
  compose:
    - {profile: arm, prefix: l_, group: left_arm}
    - {profile: arm, prefix: r_, group: right_arm}
)"))["robot"];
  EXPECT_EQ(robot["joint_groups"].get<std::string>("left_arm"), "l_");
  EXPECT_EQ(robot["joint_groups"].get<std::string>("right_arm"), "r_");
  EXPECT_EQ(robot.getVector("home_q").size(), 4u);
}

TEST_F(Composition, BadCompositionsAreNamedByKeyAndValue) {
  struct Case {
    const char* what;
    std::string rest;
    std::vector<std::string> expected;  // substrings of the error
  };
  write("robots/nested.yaml", std::string(kDuoHead) + kTwoArms);
  write("robots/bare.yaml", "name: bare\nurdf: bare.urdf\nmujoco: {model: bare.xml}\n");
  write("robots/odd.yaml", "name: odd\nurdf: odd.urdf\nmujoco: {model: odd.xml}\nfoo: 1\n");
  const std::vector<Case> cases = {
      {"repeated prefix",
       "compose:\n  - {profile: arm, prefix: left_}\n  - {profile: arm, prefix: left_}\n",
       {"robot.compose[1].prefix", "'left_'", "earlier part"}},
      {"repeated group",
       "compose:\n  - {profile: arm, prefix: a_, group: g}\n  - {profile: arm, prefix: b_, "
       "group: g}\n",
       {"robot.compose[1]", "joint group 'g'"}},
      {"unknown profile",
       "compose:\n  - {profile: arm, prefix: a_}\n  - {profile: nosuch, prefix: b_}\n",
       {"robot.compose[1].profile", "unknown robot profile 'nosuch'"}},
      {"nested compose",
       "compose:\n  - {profile: nested, prefix: a_}\n",
       {"robot.compose[0].profile", "'nested'", "nested compose is not supported"}},
      {"per-joint key in one part only",
       "compose:\n  - {profile: arm, prefix: a_}\n  - {profile: bare, prefix: b_}\n",
       {"robot.compose", "acceleration_limits", "'b_'", "'bare'"}},
      {"a part key composition cannot combine",
       "compose:\n  - {profile: odd, prefix: a_}\n",
       {"foo", "does not know how to combine", "'odd'"}},
      {"a per-robot key in the composed profile",
       std::string("home_q: [0, 0, 0, 0]\n") + kTwoArms,
       {"robot.home_q", "part profiles"}},
      {"cross_collision names no capsule",
       "compose:\n  - {profile: arm, prefix: a_, cross_collision: [nosuch]}\n",
       {"robot.compose[0].cross_collision[0]", "no capsule 'nosuch'"}},
      {"empty compose", "compose: []\n", {"robot.compose", "non-empty list"}},
      {"unknown part key",
       "compose:\n  - {profile: arm, prefix: a_, prefx: b_}\n",
       {"robot.compose[0]", "prefx"}},
  };
  for (const Case& c : cases) {
    const std::string error = duoError(c.rest);
    ASSERT_FALSE(error.empty()) << c.what;
    for (const std::string& part : c.expected) {
      EXPECT_NE(error.find(part), std::string::npos)
          << c.what << ": '" << part << "' not in " << error;
    }
  }
}

// The shipped two-Panda profile (configs/robots/dual_panda.yaml) from the shipped Panda's.
TEST(DualPanda, IsTwoPrefixedPandasWithPairsBetweenThem) {
  const Node panda = loadString("robot: panda\n", "inline.yaml")["robot"];
  const Node dual = loadString("robot: dual_panda\n", "inline.yaml")["robot"];
  for (const char* key : {"acceleration_limits", "torque_rate_limits", "velocity_limits",
                          "effort_limits", "home_q"}) {
    std::vector<double> twice = panda.getVector(key);
    twice.insert(twice.end(), twice.begin(), twice.end());
    EXPECT_EQ(dual.getVector(key), twice) << key;
  }
  const size_t capsules = panda["capsules"].size(), fixed = panda["fixed_capsules"].size();
  EXPECT_EQ(dual["capsules"].size(), 2 * capsules);
  EXPECT_EQ(dual["fixed_capsules"].size(), 2 * fixed);
  const size_t per_arm = capsules + fixed;
  const Pairs pairs = pairsOf(dual["self_collision_pairs"]);
  EXPECT_EQ(pairs.size(),
            2 * panda["self_collision_pairs"].size() + per_arm * per_arm - fixed * fixed);
  const std::set<std::pair<std::string, std::string>> all(pairs.begin(), pairs.end());
  EXPECT_TRUE(all.count({"left_panda_pad", "right_panda_pad"}));
  EXPECT_TRUE(all.count({"left_panda_hand", "right_panda_link4"}));
  EXPECT_TRUE(all.count({"right_panda_link0", "right_panda_link5"})) << "the right arm's own";
  EXPECT_FALSE(all.count({"left_panda_link0", "right_panda_link0"}));
  const Pairs excluded = pairsOf(dual["mujoco"]["exclude_contacts"]);
  EXPECT_EQ(excluded.size(), 2 * panda["mujoco"]["exclude_contacts"].size());
  EXPECT_EQ(excluded[0], (std::pair<std::string, std::string>{"world", "left_panda_link1"}));
  EXPECT_EQ(dual["joint_groups"].get<std::string>("left_arm"), "left_");
  EXPECT_EQ(dual["joint_groups"].get<std::string>("right_arm"), "right_");
  EXPECT_EQ(dual["mujoco"].get<std::string>("model"), "dual_panda_robot.xml");
}

}  // namespace
}  // namespace jolt::config
