// Vision-guided strike (docs/vision.md "Closed loop"; configs/vision_strike.yaml), in lock-step
// in one process with the real parts: jolt::sim (MuJoCo + command gate), OSMesa renderings of
// cam_front at 10 Hz, the real VisionNode (AprilTags -> OBJECT_POSE over memq://) and the real
// ControllerNode (impact-aware QP). The box is placed at a seeded random pose that only the
// simulator knows; OBJECT_POSE reaches the controller 50 ms after the image (a fixed latency
// keeps the run deterministic; jolt-vision needs ~10-30 ms per frame here).
// Judged on SIM_TRUTH: where the pad hit the box (box frame) against the aim point, bound
// flags, the vision error against the true box pose at each image time, static and while the
// arm pushes the box (printed as a time series, CSV in build/scenario_vision/).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "controller_node.h"
#include "jolt/control/impact_model.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/lcmio/bus.h"
#include "jolt/logtool/plot.h"
#include "jolt/model/algorithms.h"
#include "jolt/sim/camera.h"
#include "jolt/test_assets/experiment.h"
#include "jolt/test_assets/golden.h"
#include "jolt/test_assets/launch.h"
#include "sim_node.h"
#include "vision_node.h"

namespace jolt {
namespace {

const std::string kConfig = std::string(JOLT_SOURCE_DIR) + "/configs/vision_strike.yaml";
// tools/experiment's run folder, else build/scenario_vision (test_assets/experiment.h).
const std::string kOutputDir = test_assets::experimentOutputDir("scenario_vision");
constexpr int64_t kVisionLatencyUs = 50000;
// The aim: the leading pad corner on the box's -x face, 3 cm above its centre (box frame).
const Eigen::Vector3d kAimPoint(-0.06, 0.0, 0.03);

Eigen::Isometry3d poseOf(const std::array<double, 3>& p, const std::array<double, 4>& q) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  pose.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  return pose;
}

Eigen::Isometry3d poseOf(const jolt_msgs::object_pose_t& msg) {
  return poseOf({msg.position[0], msg.position[1], msg.position[2]},
                {msg.orientation[0], msg.orientation[1], msg.orientation[2], msg.orientation[3]});
}

double angleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

bool isRobotBody(const std::string& name) { return name.rfind("panda_", 0) == 0; }

struct VisionSample {
  double time = 0;               // image time [s]
  std::string phase;             // controller phase when the image was taken
  double position_error_mm = 0;  // |p_vision - p_truth| at the image time
  double orientation_error_deg = 0;
  double box_speed = 0;  // true box speed at the image time [m/s]
  int num_tags = 0;
};

struct StrikeRun {
  std::string label;  // "seed N" or the explicit placement
  Eigen::Isometry3d box_initial = Eigen::Isometry3d::Identity();  // truth
  bool finished = false;
  std::string end_phase;
  bool hit_box = false;
  Eigen::Vector3d hit_in_box = Eigen::Vector3d::Zero();  // first contact point, true box frame
  double contact_velocity = 0;                           // SIM_TRUTH impact record [m/s]
  double impulse = 0;                                    // [N s]
  // The impact-aware rows' prediction for the measured pre-impact state (wall model: the
  // surface does not move) [N s].
  double impulse_predicted = 0;
  bool detected = false;
  int64_t violations = 0;
  int64_t robot_other_impacts = 0;  // robot impacts on anything but the box
  double box_travel = 0;            // along the initial box x axis [m]
  double box_tilt_deg = 0;          // final tilt of the box z axis
  std::vector<VisionSample> samples;
  int poses_delivered = 0, frames = 0;
  std::string last_status;  // task errors and active rows of the last cycle (diagnostics)
  // Each phase entered and how long it ran [s] (the last one until the sequence ended).
  std::vector<std::pair<std::string, double>> phase_durations;
  std::string golden_name;                   // "vision_strike_seed<N>" for seeded runs, else empty
  test_assets::RobotStateStreamHash stream;  // every state the controller answered
};

// Where the simulator puts the box: a seeded random draw of the scenario's placement, or an
// explicit pose (the corners of the placement range).
struct Placement {
  uint64_t seed = 0;
  bool explicit_pose = false;
  double x = 0, y = 0, yaw_deg = 0;
};

const Placement kCorners[] = {
    {0, true, 0.66, -0.04, 15},  {0, true, 0.66, -0.16, 15},  {0, true, 0.66, -0.04, -15},
    {0, true, 0.66, -0.16, -15}, {0, true, 0.72, -0.04, 15},  {0, true, 0.72, -0.16, 15},
    {0, true, 0.72, -0.04, -15}, {0, true, 0.72, -0.16, -15},
};

StrikeRun runStrike(const Placement& placement) {
  StrikeRun run;
  char label[96];
  if (placement.explicit_pose) {
    std::snprintf(label, sizeof(label), "box at (%.2f, %.2f) yaw %+.0f deg", placement.x,
                  placement.y, placement.yaw_deg);
  } else {
    std::snprintf(label, sizeof(label), "seed %llu",
                  static_cast<unsigned long long>(placement.seed));
    run.golden_name = "vision_strike_seed" + std::to_string(placement.seed);
  }
  run.label = label;
  config::Node root = config::loadFile(kConfig);
  YAML::Node yaml = root.yaml();
  YAML::Node box = yaml["sim"]["object_poses"][0];
  if (placement.explicit_pose) {
    box.remove("random");
    box["position"][0] = placement.x;
    box["position"][1] = placement.y;
    box["yaw_deg"] = placement.yaw_deg;
  } else {
    box["random"]["seed"] = placement.seed;
  }
  const sim_node::SimNodeConfig sim_config = sim_node::parseConfig(root);
  sim::Simulator simulator(sim_config.sim);
  sim::CommandGate gate(simulator.limits(), sim::GatePolicy{});
  lcmio::Bus bus("memq://");
  controller::ControllerNode controller(root, bus);
  vision_node::VisionNode vision(vision_node::parseConfig(root), bus);
  std::deque<jolt_msgs::object_pose_t> in_flight;
  bus.subscribe<jolt_msgs::object_pose_t>(
      "OBJECT_POSE", [&](const jolt_msgs::object_pose_t& msg, const lcmio::ReceiveInfo&) {
        in_flight.push_back(msg);
      });

  const sim_node::CameraConfig& camera = sim_config.cameras.at(0);
  sim::CameraRenderer renderer(simulator.model(), camera.width, camera.height);
  const int camera_id = renderer.cameraId(camera.name);
  mjData* view = mj_makeData(simulator.model());
  const int render_every = static_cast<int>(std::lround(1.0 / (camera.rate_hz * 0.001)));

  auto trueBox = [&]() -> std::pair<Eigen::Isometry3d, double> {
    for (const sim::ObjectState& object : simulator.truth().objects) {
      if (object.name != "box") continue;
      const Eigen::Vector3d v(object.linear_velocity[0], object.linear_velocity[1],
                              object.linear_velocity[2]);
      return {poseOf(object.position, object.orientation), v.norm()};
    }
    ADD_FAILURE() << "no box on SIM_TRUTH";
    return {Eigen::Isometry3d::Identity(), 0.0};
  };
  // Truth and phase at each image time, to judge each OBJECT_POSE at the time of its image.
  struct Truth {
    Eigen::Isometry3d box;
    double speed;
    std::string phase;
  };
  std::map<int64_t, Truth> truth_at_image;
  std::map<int64_t, Eigen::Isometry3d> box_by_utime;
  std::map<int64_t, std::vector<double>> q_by_utime;

  // One braked step (no command yet) fills SIM_TRUTH.
  simulator.step(gate.decide(simulator.seq(), simulator.state().q, simulator.state().qd));
  run.box_initial = trueBox().first;
  std::string file = run.label;
  for (char& c : file) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-') c = '_';
  }
  std::ofstream csv(kOutputDir + "/strike_" + file + ".csv");
  csv << "t,phase,position_error_mm,orientation_error_deg,box_speed,num_tags\n";
  const int64_t first_utime = simulator.utime();  // the controller's clock starts here
  const int max_steps = 14000;
  for (int step = 0; step < max_steps; ++step) {
    const int64_t utime = simulator.utime();
    box_by_utime[utime] = trueBox().first;
    q_by_utime[utime] = simulator.state().q;
    // Camera frame of this state -> jolt-vision.
    if (simulator.seq() % render_every == 0) {
      mju_copy(view->qpos, simulator.data()->qpos, simulator.model()->nq);
      mju_copy(view->qvel, simulator.data()->qvel, simulator.model()->nv);
      mj_forward(simulator.model(), view);
      const sim::CameraImage image =
          renderer.render(view, camera_id, camera.width, camera.height, utime);
      const auto [box, speed] = trueBox();
      truth_at_image[utime] = {box, speed, controller.sequencer()->phaseName()};
      bus.publish(camera.channel, sim_node::toMessage(image, simulator.seq()));
      vision.spinOnce(std::chrono::microseconds(0));
      while (bus.handleOnce(std::chrono::microseconds(0))) {
      }
      ++run.frames;
    }
    // OBJECT_POSE reaches the controller kVisionLatencyUs after its image.
    while (!in_flight.empty() && in_flight.front().utime + kVisionLatencyUs <= utime) {
      const jolt_msgs::object_pose_t msg = in_flight.front();
      in_flight.pop_front();
      if (msg.status != jolt_msgs::object_pose_t::STATUS_OK) continue;
      controller.onObjectPose(msg);
      ++run.poses_delivered;
      const auto it = truth_at_image.find(msg.utime);
      if (it == truth_at_image.end()) continue;
      const Eigen::Isometry3d seen = poseOf(msg);
      VisionSample sample;
      sample.time = 1e-6 * static_cast<double>(msg.utime);
      sample.phase = it->second.phase;
      sample.position_error_mm = 1e3 * (seen.translation() - it->second.box.translation()).norm();
      sample.orientation_error_deg = angleDeg(seen.linear(), it->second.box.linear());
      sample.box_speed = it->second.speed;
      sample.num_tags = msg.num_tags;
      run.samples.push_back(sample);
      csv << sample.time << "," << sample.phase << "," << sample.position_error_mm << ","
          << sample.orientation_error_deg << "," << sample.box_speed << "," << sample.num_tags
          << "\n";
    }
    const jolt_msgs::robot_state_t state_message = sim_node::toMessage(simulator.state());
    run.stream.add(state_message);
    const auto command = controller.onState(state_message);
    if (!command) {
      ADD_FAILURE() << run.label << ": state rejected at step " << step;
      break;
    }
    const control::Sequencer& sequencer = *controller.sequencer();
    if (!sequencer.failed() && step % 50 == 0) {
      // Task errors and active rows while the sequence runs (diagnostics when it fails).
      const jolt_msgs::control_status_t& status = controller.lastStatus();
      run.last_status = status.phase + ": ";
      for (int k = 0; k < status.num_tasks; ++k) {
        run.last_status += status.task_names[k] + "=" + std::to_string(status.task_errors[k]) + " ";
      }
      run.last_status += "| active:";
      for (const std::string& row : status.active_rows) run.last_status += " " + row;
    }
    if (sequencer.finished() || sequencer.failed()) {
      run.finished = sequencer.finished() && !sequencer.failed();
      break;
    }
    gate.offer(sim_node::fromMessage(*command), simulator.seq());
    simulator.step(gate.decide(simulator.seq(), simulator.state().q, simulator.state().qd));
    for (const sim::ImpactRecord& record : simulator.truth().impacts) {
      const bool robot1 = isRobotBody(record.body1), robot2 = isRobotBody(record.body2);
      if (robot1 == robot2) continue;  // box on table, robot self-contact
      const std::string other = robot1 ? record.body2 : record.body1;
      if (other != "box") {
        ++run.robot_other_impacts;
        continue;
      }
      if (run.hit_box) continue;
      run.hit_box = true;
      run.contact_velocity = -record.normal_velocity_before;
      run.impulse = std::abs(record.impulse_normal);
      const auto q = q_by_utime.find(record.utime_start - 1000);
      const auto* impact =
          controller.qp()->constraintAs<control::ImpactConstraint>("impact[box_face]");
      if (q != q_by_utime.end() && impact) {
        const model::Model& model = controller.model();
        model::Data data(model);
        model::update(
            model, data, Eigen::Map<const Eigen::VectorXd>(q->second.data(), model.nv()),
            Eigen::Map<const Eigen::VectorXd>(record.joint_velocity_before.data(), model.nv()));
        control::ImpactModel prediction(model, impact->impactModel().contact());
        prediction.update(data, 0.0);
        run.impulse_predicted = prediction.contact().normal.dot(prediction.maps().impulse.offset);
      }
      auto box = box_by_utime.lower_bound(record.utime_start);
      if (box == box_by_utime.end()) box = std::prev(box_by_utime.end());
      run.hit_in_box = box->second.inverse() *
                       Eigen::Vector3d(record.position[0], record.position[1], record.position[2]);
    }
  }
  mj_deleteData(view);
  run.end_phase = controller.sequencer()->phaseName();
  const auto& history = controller.sequencer()->history();
  const double end_time =
      1e-6 * static_cast<double>(simulator.utime()) - 1e-6 * static_cast<double>(first_utime);
  for (size_t i = 0; i < history.size(); ++i) {
    const double next = i + 1 < history.size() ? history[i + 1].second : end_time;
    run.phase_durations.emplace_back(history[i].first, next - history[i].second);
  }
  run.detected = controller.impactEventCount() > 0;
  run.violations = simulator.truth().total_bound_violations;
  const Eigen::Isometry3d box_final = trueBox().first;
  run.box_travel =
      run.box_initial.linear().col(0).dot(box_final.translation() - run.box_initial.translation());
  run.box_tilt_deg = std::acos(std::clamp(box_final.linear()(2, 2), -1.0, 1.0)) * 180.0 / M_PI;
  return run;
}

// The limits the plot draws in red [mm]: docs/vision.md's static target and the config's
// expect.vision.max_position_error (both asserted by VisionErrorStaticAndWhilePushed).
constexpr double kStaticLimitMm = 3.0;
constexpr double kMovingLimitMm = 5.0;

// vision_error.png in the experiment's folder: one panel per strike, the vision position error
// against SIM_TRUTH at each image time, the limits in red, dotted: the phase of the first image
// in each phase; the series as vision_error_<k>.dat.
void plotVisionError(const std::vector<StrikeRun>& runs) {
  namespace plot = logtool::plot;
  constexpr int kColumns = 2;
  const int rows = static_cast<int>((runs.size() + kColumns - 1) / kColumns);
  std::ostringstream s;
  s << "set terminal pngcairo size 1400," << 300 * rows << " noenhanced\nset output '" << kOutputDir
    << "/vision_error.png'\nset multiplot layout " << rows << "," << kColumns
    << " title 'vision-guided strike (configs/vision_strike.yaml): |p_vision - p_truth| at the "
       "image time (red: 3 mm static target, 5 mm expect)'\n"
    << "set grid\nset xlabel 't [s]'\nset ylabel 'mm'\n"
    << plot::kKeyOffData << plot::kBoundsInView;
  for (size_t k = 0; k < runs.size(); ++k) {
    const std::string data = kOutputDir + "/vision_error_" + std::to_string(k) + ".dat";
    std::ofstream out(data);
    out << "# t_s position_error_mm orientation_error_deg\n";
    std::vector<plot::PhaseMark> phases;
    for (const VisionSample& sample : runs[k].samples) {
      out << sample.time << " " << sample.position_error_mm << " " << sample.orientation_error_deg
          << "\n";
      if (phases.empty() || phases.back().second != sample.phase) {
        phases.push_back({sample.time, sample.phase});
      }
    }
    s << plot::phaseMarkers(phases) << "set title '" << runs[k].label << "'\nplot '" << data
      << "' using 1:2 " << plot::kDataStyle << " title 'position error', " << kStaticLimitMm << " "
      << plot::kBoundStyle << " title 'static 3 mm', " << kMovingLimitMm << " " << plot::kBoundStyle
      << " dt 2 title 'moving 5 mm'\n";
  }
  s << "unset multiplot\n";
  plot::runGnuplot(kOutputDir + "/vision_error.gp", s.str());
}

class VisionStrike : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::filesystem::create_directories(kOutputDir);
    // Seeds whose draws spread over the placement range (x, y, yaw), then the corners of the
    // range (0.69 +- 0.03, -0.10 +- 0.06, +-15 deg) where the reach is tightest.
    for (uint64_t seed : {4, 6, 7, 10}) runs_.push_back(runStrike({seed}));
    for (const Placement& corner : kCorners) runs_.push_back(runStrike(corner));
    plotVisionError(runs_);
    std::printf(
        "\n%-32s  box x, y [m]  yaw [deg] | hit (box frame) [mm]    v_c [m/s] impulse [Ns] "
        "(predicted) | travel [mm] tilt [deg] | end\n",
        "run");
    for (const StrikeRun& run : runs_) {
      const Eigen::Vector3d p = run.box_initial.translation();
      const double yaw = std::atan2(run.box_initial.linear()(1, 0), run.box_initial.linear()(0, 0));
      std::printf(
          "%-32s  %6.3f %6.3f  %8.2f | %6.1f %6.1f %6.1f  %8.3f  %8.3f (%6.3f) | %8.1f  %6.2f | "
          "%s\n",
          run.label.c_str(), p.x(), p.y(), yaw * 180.0 / M_PI, 1e3 * run.hit_in_box.x(),
          1e3 * run.hit_in_box.y(), 1e3 * run.hit_in_box.z(), run.contact_velocity, run.impulse,
          run.impulse_predicted, 1e3 * run.box_travel, run.box_tilt_deg, run.end_phase.c_str());
    }
    std::printf("\nphase durations [s]:\n");
    for (const StrikeRun& run : runs_) {
      std::printf("  %-32s", run.label.c_str());
      for (const auto& [phase, duration] : run.phase_durations) {
        std::printf(" %s %.2f", phase.c_str(), duration);
      }
      std::printf("\n");
    }
    std::printf(
        "\nvision error against SIM_TRUTH at the image time (%s):\n"
        "   t [s]  phase      |dp| [mm] |dR| [deg] box speed [m/s] tags\n",
        runs_[0].label.c_str());
    for (const VisionSample& s : runs_[0].samples) {
      std::printf("  %6.2f  %-9s  %8.2f  %8.2f  %10.3f  %d\n", s.time, s.phase.c_str(),
                  s.position_error_mm, s.orientation_error_deg, s.box_speed, s.num_tags);
    }
  }
  static std::vector<StrikeRun> runs_;
};
std::vector<StrikeRun> VisionStrike::runs_;

// The in-process lock-step loop is deterministic: each seeded run's ROBOT_STATE stream keeps its
// golden hash (tests/golden/robot_state_hashes.txt).
TEST_F(VisionStrike, SeededRunsMatchTheirGoldenStreams) {
  int checked = 0;
  for (const StrikeRun& run : runs_) {
    if (run.golden_name.empty()) continue;
    test_assets::expectGolden(run.golden_name, run.stream);
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

TEST_F(VisionStrike, RandomBoxPosesDiffer) {
  // The seeds place the box differently (the controller is not tuned to one pose): every pair
  // differs by more than 2 cm or 5 deg.
  for (size_t i = 0; i < runs_.size(); ++i) {
    for (size_t j = i + 1; j < runs_.size(); ++j) {
      const double distance =
          (runs_[i].box_initial.translation() - runs_[j].box_initial.translation()).norm();
      const double angle = angleDeg(runs_[i].box_initial.linear(), runs_[j].box_initial.linear());
      EXPECT_TRUE(distance > 0.02 || angle > 5.0) << runs_[i].label << ", " << runs_[j].label;
    }
  }
}

TEST_F(VisionStrike, SequenceCompletesAndTheImpactIsDetected) {
  for (const StrikeRun& run : runs_) {
    EXPECT_TRUE(run.finished) << run.label << " ended in " << run.end_phase << ": "
                              << run.last_status;
    EXPECT_TRUE(run.detected) << run.label;
    // Every phase ended on its own criteria, not on its timeout (on_timeout: next would hide a
    // retreat that never gets there): the timeouts of configs/vision_strike.yaml.
    const std::map<std::string, double> timeouts = {
        {"look", 5.0}, {"aim", 4.0}, {"strike", 2.0}, {"retreat", 3.0}};
    for (const auto& [phase, duration] : run.phase_durations) {
      const auto timeout = timeouts.find(phase);
      if (timeout == timeouts.end()) continue;
      EXPECT_LT(duration, timeout->second - 0.01) << run.label << ": phase " << phase;
    }
    EXPECT_GT(run.frames, 30) << run.label;
    EXPECT_GT(run.poses_delivered, 20) << run.label;
  }
}

TEST_F(VisionStrike, PadHitsTheAimedFaceWhereVisionSaidItWas) {
  for (const StrikeRun& run : runs_) {
    ASSERT_TRUE(run.hit_box) << run.label;
    EXPECT_EQ(run.robot_other_impacts, 0) << run.label;
    // On the -x face (the contact lies on it) and within 1 cm of the aim point on the face.
    EXPECT_NEAR(run.hit_in_box.x(), kAimPoint.x(), 0.004) << run.label;
    EXPECT_NEAR(run.hit_in_box.y(), kAimPoint.y(), 0.010) << run.label;
    EXPECT_NEAR(run.hit_in_box.z(), kAimPoint.z(), 0.010) << run.label;
    EXPECT_GT(run.contact_velocity, 0.1) << run.label << ": not a swift hit";
    // The wall model of the rows over-predicts the free box's impulse: conservative.
    EXPECT_GT(run.impulse_predicted, run.impulse) << run.label;
  }
}

TEST_F(VisionStrike, WritesTheVisionErrorPlot) {
  EXPECT_TRUE(std::filesystem::is_regular_file(kOutputDir + "/vision_error.png"));
  EXPECT_TRUE(std::filesystem::is_regular_file(kOutputDir + "/vision_error_0.dat"));
}

TEST_F(VisionStrike, NoHardwareBoundIsExceeded) {
  for (const StrikeRun& run : runs_) EXPECT_EQ(run.violations, 0) << run.label;
}

TEST_F(VisionStrike, TheBoxIsPushedAlongTheStrikeDirection) {
  for (const StrikeRun& run : runs_) {
    EXPECT_GT(run.box_travel, 0.04) << run.label;
    EXPECT_LT(run.box_tilt_deg, 2.0) << run.label << ": the box tipped";
  }
}

TEST_F(VisionStrike, VisionErrorStaticAndWhilePushed) {
  for (const StrikeRun& run : runs_) {
    double static_position = 0, static_angle = 0, moving_position = 0, moving_angle = 0;
    int moving = 0;
    for (const VisionSample& s : run.samples) {
      if (s.box_speed < 1e-3) {
        static_position = std::max(static_position, s.position_error_mm);
        static_angle = std::max(static_angle, s.orientation_error_deg);
      } else {
        ++moving;
        moving_position = std::max(moving_position, s.position_error_mm);
        moving_angle = std::max(moving_angle, s.orientation_error_deg);
      }
    }
    std::printf(
        "%s: vision max error static %.2f mm / %.2f deg, moving (%d frames) %.2f mm"
        " / %.2f deg\n",
        run.label.c_str(), static_position, static_angle, moving, moving_position, moving_angle);
    // The box stands ~0.9 m from cam_front (docs/vision.md targets: 3 mm / 1 deg within 1 m).
    EXPECT_LT(static_position, kStaticLimitMm) << run.label;
    EXPECT_LT(static_angle, 1.0) << run.label;
    EXPECT_GE(moving, 3) << run.label << ": the pushed box was hardly seen moving";
    EXPECT_LT(moving_position, kMovingLimitMm) << run.label;
    EXPECT_LT(moving_angle, 2.0) << run.label;
  }
}

}  // namespace
}  // namespace jolt
