// The typed-config machinery (issue 14): one Serialize per struct read by the one generic loader
// (config::load), `include:` fragments with provenance, `robot: <name>` profiles, and the Node
// assignment regression.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"
#include "jolt/config/yaml_archive.h"

namespace jolt::config {
namespace {

namespace fs = std::filesystem;

template <class Body>
std::string errorOf(Body body) {
  try {
    body();
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

struct Gains {
  double stiffness = 10.0;
  Eigen::VectorXd damping;
  void Serialize(Archive* a) {
    a->Visit("stiffness", &stiffness, Range(0.0, 1e4));
    a->Visit("damping", &damping, PerJoint(AtLeast(0.0)).broadcast());
  }
};

enum class Law { kHold, kQp };

struct Section {
  std::string frame;
  Law law = Law::kHold;
  int iterations = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Gains gains;
  std::vector<Gains> stages;
  std::optional<Gains> extra;
  std::vector<std::pair<std::string, std::string>> pairs;
  std::vector<std::string> modes;
  std::map<std::string, std::string> env;
  std::vector<int> cpus;
  void Serialize(Archive* a) {
    a->Visit("frame", &frame, Required().nonEmpty());
    a->VisitChoice("law", &law, {{"hold", Law::kHold}, {"qp", Law::kQp}});
    a->Visit("iterations", &iterations, Range(0, 100));
    a->Visit("normal", &normal, Unit());
    a->Visit("gains", &gains);
    a->Visit("stages", &stages);
    a->Visit("extra", &extra);
    a->Visit("pairs", &pairs);
    a->Visit("modes", &modes, OneOf({"walk", "run"}));
    a->Visit("env", &env, NonEmpty());
    a->Visit("cpus", &cpus, Range(0, 7));
  }
};

Section load(const std::string& text) {
  return config::load<Section>(loadString(text, "s.yaml"), Dimensions{3});
}

TEST(ConfigArchive, DefaultsAreWrittenOnceAndKeptForAbsentKeys) {
  const Section s = load("frame: hand\n");
  EXPECT_EQ(s.frame, "hand");
  EXPECT_EQ(s.law, Law::kHold);
  EXPECT_EQ(s.gains.stiffness, 10.0);
  EXPECT_FALSE(s.extra.has_value());
  EXPECT_TRUE(s.normal.isApprox(Eigen::Vector3d::UnitZ()));
}

TEST(ConfigArchive, ReadsEveryFieldKind) {
  const Section s = load(
      "frame: hand\nlaw: qp\niterations: 7\nnormal: [2, 0, 0]\n"
      "gains: {stiffness: 5, damping: 2}\nstages: [{stiffness: 1}, {stiffness: 2}]\n"
      "extra: {damping: [1, 2, 3]}\npairs: [[a, b], [c, d]]\n");
  EXPECT_EQ(s.law, Law::kQp);
  EXPECT_EQ(s.iterations, 7);
  EXPECT_TRUE(s.normal.isApprox(Eigen::Vector3d::UnitX())) << "Unit() normalises";
  EXPECT_EQ(s.gains.damping, Eigen::VectorXd::Constant(3, 2.0)) << "a number broadcasts per joint";
  ASSERT_EQ(s.stages.size(), 2u);
  EXPECT_EQ(s.stages[1].stiffness, 2.0);
  ASSERT_TRUE(s.extra.has_value());
  EXPECT_EQ(s.extra->damping, Eigen::Vector3d(1, 2, 3));
  ASSERT_EQ(s.pairs.size(), 2u);
  EXPECT_EQ(s.pairs[1].second, "d");
}

TEST(ConfigArchive, ReadsStringMapsAndIntegerLists) {
  const Section s = load("frame: h\nenv: {A: '1', B: two}\ncpus: [0, 3]\n");
  EXPECT_EQ(s.env, (std::map<std::string, std::string>{{"A", "1"}, {"B", "two"}}));
  EXPECT_EQ(s.cpus, (std::vector<int>{0, 3}));
  const std::string nested = errorOf([] { load("frame: h\nenv: {A: [1]}\n"); });
  EXPECT_NE(nested.find("env.A"), std::string::npos) << nested;
  EXPECT_NE(errorOf([] { load("frame: h\nenv: {A: ''}\n"); }).find("env.A"), std::string::npos);
  const std::string fractional = errorOf([] { load("frame: h\ncpus: [1.5]\n"); });
  EXPECT_NE(fractional.find("cpus"), std::string::npos) << fractional;
  EXPECT_NE(fractional.find("integer"), std::string::npos) << fractional;
  EXPECT_NE(errorOf([] { load("frame: h\ncpus: [9]\n"); }).find("cpus[0]"), std::string::npos);
}

TEST(ConfigArchive, ErrorsNameTheFileKeyPathAndValue) {
  const std::string required = errorOf([] { load("law: qp\n"); });
  EXPECT_NE(required.find("s.yaml: "), std::string::npos) << required;
  EXPECT_NE(required.find("missing required key 'frame'"), std::string::npos) << required;
  // Regression: an absent optional (`extra`) was missing from the allowed keys of the message.
  const std::string top_typo = errorOf([] { load("frame: h\nextr: {}\n"); });
  EXPECT_NE(top_typo.find("gains, stages, extra, pairs"), std::string::npos) << top_typo;
  const std::string typo = errorOf([] { load("frame: h\ngains: {stifness: 1}\n"); });
  EXPECT_NE(typo.find("gains"), std::string::npos) << typo;
  EXPECT_NE(typo.find("stifness"), std::string::npos) << typo;
  EXPECT_NE(typo.find("stiffness"), std::string::npos) << "allowed keys listed: " << typo;
  const std::string range = errorOf([] { load("frame: h\ngains: {stiffness: -1}\n"); });
  EXPECT_NE(range.find("gains.stiffness"), std::string::npos) << range;
  EXPECT_NE(range.find("-1"), std::string::npos) << range;
  const std::string size = errorOf([] { load("frame: h\ngains: {damping: [1, 2]}\n"); });
  EXPECT_NE(size.find("gains.damping"), std::string::npos) << size;
  EXPECT_NE(size.find("3"), std::string::npos) << "the joint count: " << size;
  const std::string choice = errorOf([] { load("frame: h\nlaw: pid\n"); });
  EXPECT_NE(choice.find("pid"), std::string::npos) << choice;
  EXPECT_NE(choice.find("qp"), std::string::npos) << choice;
  const std::string list =
      errorOf([] { load("frame: h\nstages: [{stiffness: 1}, {stiffness: x}]\n"); });
  EXPECT_NE(list.find("stages[1].stiffness"), std::string::npos) << list;
  const std::string listed_choice = errorOf([] { load("frame: h\nmodes: [run, fly]\n"); });
  EXPECT_NE(listed_choice.find("modes[1]"), std::string::npos) << listed_choice;
  EXPECT_NE(listed_choice.find("fly"), std::string::npos) << listed_choice;
  EXPECT_NE(listed_choice.find("walk"), std::string::npos) << listed_choice;
  EXPECT_NE(errorOf([] { load("frame: h\nnormal: [0, 0, 0]\n"); }).find("normal"),
            std::string::npos);
  EXPECT_NE(errorOf([] { load("frame: h\niterations: 1.5\n"); }).find("iterations"),
            std::string::npos);
}

// A scratch config folder for the fragment tests.
class ConfigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("jolt_config_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "robots");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  fs::path dir_;
};

TEST_F(ConfigFiles, IncludedFragmentsMergeAndSayWhereAKeyCameFrom) {
  const std::string limits = write("limits.yaml", "sim:\n  qd_max: [1, 2]\n  timestep: 0.001\n");
  const std::string scenario =
      write("scenario.yaml", "include: limits.yaml\nsim:\n  timestep: 0.002\n  scene: s.xml\n");
  const Node root = loadFile(scenario);
  EXPECT_EQ(root["sim"].getVector("qd_max"), (std::vector<double>{1, 2}));
  EXPECT_EQ(root["sim"].get<double>("timestep"), 0.002) << "the including file overrides";
  EXPECT_EQ(root["sim"]["qd_max"].source(), limits);
  EXPECT_EQ(root["sim"]["scene"].source(), scenario);
  // A bad value from the fragment is named in the fragment.
  const std::string error = errorOf([&] { root["sim"]["qd_max"][0].fail("too slow"); });
  EXPECT_NE(error.find(limits), std::string::npos) << error;
  EXPECT_NE(error.find("sim.qd_max[0]: too slow"), std::string::npos) << error;
}

TEST_F(ConfigFiles, MissingOrConflictingFragmentsAreErrors) {
  const std::string missing = write("a.yaml", "include: nowhere.yaml\n");
  const std::string what = errorOf([&] { loadFile(missing); });
  EXPECT_NE(what.find("cannot find included file 'nowhere.yaml'"), std::string::npos) << what;
  write("one.yaml", "x: 1\n");
  write("two.yaml", "x: 2\n");
  const std::string both = write("both.yaml", "include: [one.yaml, two.yaml]\n");
  EXPECT_NE(errorOf([&] { loadFile(both); }).find("x"), std::string::npos);
}

TEST_F(ConfigFiles, RobotNameBringsItsProfile) {
  write("robots/arm.yaml", "name: arm\nvelocity_limits: [1, 2]\n");
  const Node root = loadFile(write("s.yaml", "robot: arm\n"));
  ASSERT_TRUE(root["robot"].isMap());
  EXPECT_EQ(root["robot"].get<std::string>("name"), "arm");
  EXPECT_EQ(root["robot"]["velocity_limits"].source(), (dir_ / "robots/arm.yaml").string());
  // The shipped Panda profile, from any folder (the configs folder is searched too).
  const Node panda = loadString("robot: panda\n", "inline.yaml");
  EXPECT_EQ(panda["robot"].get<std::string>("name"), "panda");
  EXPECT_EQ(panda["robot"].getVector("effort_limits").size(), 7u);
  EXPECT_NE(errorOf([&] {
              loadFile(write("t.yaml", "robot: nosuchrobot\n"));
            }).find("robots/nosuchrobot.yaml"),
            std::string::npos);
}

// Regression: assigning one Node to another wrote the right-hand value into the left-hand
// document (yaml-cpp's Node::operator= assigns through), so `node = node["child"]` walking a
// config corrupted it for every later reader. Assignment now rebinds.
TEST(ConfigNode, AssignmentRebindsInsteadOfWritingIntoTheDocument) {
  const Node root = loadString("a: {b: 1}\nc: 2\n", "doc.yaml");
  Node walker = root["a"];
  walker = root["c"];
  EXPECT_EQ(walker.as<int>(), 2);
  EXPECT_TRUE(root["a"].isMap()) << "the document's a was overwritten";
  EXPECT_EQ(root["a"].get<int>("b"), 1);
  EXPECT_EQ(walker.path(), "c");
}

}  // namespace
}  // namespace jolt::config
