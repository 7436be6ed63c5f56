#include "jolt/logtool/poses.h"

#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "jolt/control/yaml/controller_config.h"
#include "jolt/logtool/messages.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::logtool {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// "x,y,z,qw,qx,qy,qz" of a pose (quaternion with w >= 0: one sign for the same rotation).
std::string poseCells(const Eigen::Isometry3d& pose) {
  Eigen::Quaterniond q(pose.linear());
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d& p = pose.translation();
  return csvNumber(p.x()) + "," + csvNumber(p.y()) + "," + csvNumber(p.z()) + "," +
         csvNumber(q.w()) + "," + csvNumber(q.x()) + "," + csvNumber(q.y()) + "," +
         csvNumber(q.z());
}

constexpr const char* kEmptyPose = ",,,,,,";

Eigen::Isometry3d poseOf(const double (&position)[3], const double (&orientation)[4]) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(position[0], position[1], position[2]);
  pose.linear() = Eigen::Quaterniond(orientation[0], orientation[1], orientation[2], orientation[3])
                      .normalized()
                      .toRotationMatrix();
  return pose;
}

// The frame of the first pose target of a CONTROL_STATUS in the log, "" if none.
std::string firstPoseTargetFrame(const std::vector<std::string>& files) {
  std::string frame;
  forEachEvent(files, [&](const Event& event) {
    if (!frame.empty() || typeName(event.data, event.size) != "control_status_t") return;
    jolt_msgs::control_status_t status;
    if (!decodeAs(event.data, event.size, status)) return;
    for (const jolt_msgs::pose_target_t& target : status.pose_targets) {
      if (!target.frame.empty()) {
        frame = target.frame;
        return;
      }
    }
  });
  return frame;
}

struct Estimate {
  int64_t log_utime;
  std::string phase;
  jolt_msgs::object_pose_t pose;
};

}  // namespace

PosesResult exportPoses(const std::vector<std::string>& files, const config::Node& scenario,
                        const std::string& out_dir, const std::string& frame, LogHealth* health) {
  const control::ScenarioRobot robot = control::scenarioRobotFromConfig(scenario);
  const model::Model& model = *robot.model;
  PosesResult result;
  result.frame = frame.empty() ? firstPoseTargetFrame(files) : frame;
  std::string frames;
  for (const model::Frame& f : model.frames()) frames += " " + f.name;
  if (result.frame.empty()) {
    throw std::invalid_argument(
        "jolt-log poses: no end-effector frame: the log has no CONTROL_STATUS pose target; give "
        "--frame NAME (frames of " +
        model.name() + ":" + frames + ")");
  }
  int frame_id = -1;
  try {
    frame_id = model.frameId(result.frame);
  } catch (const std::out_of_range&) {
    throw std::invalid_argument("jolt-log poses: no frame '" + result.frame + "' in the model " +
                                model.name() + " (" + robot.urdf + "; frames:" + frames + ")");
  }
  std::filesystem::create_directories(out_dir);
  result.ee_csv = out_dir + "/ee_pose.csv";
  result.objects_csv = out_dir + "/objects.csv";
  std::ofstream ee(result.ee_csv);
  if (!ee) throw std::runtime_error("jolt-log: cannot write '" + result.ee_csv + "'");
  ee << "log_utime,phase,utime,seq,x,y,z,qw,qx,qy,qz\n";
  model::Data data(model);
  Eigen::VectorXd q(model.nv());
  std::string phase;
  bool have_last = false;
  int64_t last_seq = 0, last_utime = 0;
  std::vector<Estimate> estimates;
  std::map<std::string, std::map<int64_t, Eigen::Isometry3d>> truth;  // object -> utime -> pose
  int64_t robot_states = 0;
  forEachEvent(
      files,
      [&](const Event& event) {
        const std::string type = typeName(event.data, event.size);
        if (type == "control_status_t") {
          jolt_msgs::control_status_t status;
          if (decodeAs(event.data, event.size, status)) phase = status.phase;
        } else if (type == "robot_state_t") {
          jolt_msgs::robot_state_t state;
          if (!decodeAs(event.data, event.size, state)) return;
          ++robot_states;
          // The lock-step re-publish of the state the simulator still waits on: one row.
          if (have_last && state.seq == last_seq && state.utime == last_utime) return;
          have_last = true;
          last_seq = state.seq;
          last_utime = state.utime;
          bool usable = static_cast<int>(state.q.size()) == model.nv();
          for (size_t i = 0; usable && i < state.q.size(); ++i) {
            usable = std::isfinite(state.q[i]);
            q[static_cast<Eigen::Index>(i)] = state.q[i];
          }
          if (!usable) {
            ++result.skipped_states;
            return;
          }
          model::forwardKinematics(model, data, q);
          ee << event.utime << "," << csvText(phase) << "," << state.utime << "," << state.seq
             << "," << poseCells(model::framePose(model, data, frame_id)) << "\n";
          ++result.states;
        } else if (type == "sim_truth_t") {
          jolt_msgs::sim_truth_t m;
          if (!decodeAs(event.data, event.size, m)) return;
          for (const jolt_msgs::object_state_t& object : m.objects) {
            truth[object.name][m.utime] = poseOf(object.position, object.orientation);
          }
        } else if (type == "object_pose_t") {
          Estimate estimate{event.utime, phase, {}};
          if (decodeAs(event.data, event.size, estimate.pose)) {
            estimates.push_back(std::move(estimate));
          }
        }
      },
      health);
  if (robot_states == 0) throw std::runtime_error("jolt-log poses: no ROBOT_STATE in the log");

  std::ofstream objects(result.objects_csv);
  if (!objects) throw std::runtime_error("jolt-log: cannot write '" + result.objects_csv + "'");
  objects << "log_utime,phase,object,camera,status,num_tags,quality,utime,est_x,est_y,est_z,"
             "est_qw,est_qx,est_qy,est_qz,truth_utime,truth_x,truth_y,truth_z,truth_qw,truth_qx,"
             "truth_qy,truth_qz,position_error_m,angle_error_deg\n";
  for (const Estimate& estimate : estimates) {
    const jolt_msgs::object_pose_t& m = estimate.pose;
    const bool ok = m.status == jolt_msgs::object_pose_t::STATUS_OK;
    const Eigen::Isometry3d seen = poseOf(m.position, m.orientation);
    objects << estimate.log_utime << "," << csvText(estimate.phase) << "," << csvText(m.object_name)
            << "," << csvText(m.camera_name) << "," << static_cast<int>(m.status) << ","
            << m.num_tags << "," << csvNumber(m.quality) << "," << m.utime << ","
            << (ok ? poseCells(seen) : kEmptyPose) << ",";
    // The latest truth sample at or before the image time.
    const auto object = truth.find(m.object_name);
    const Eigen::Isometry3d* true_pose = nullptr;
    if (object != truth.end()) {
      auto it = object->second.upper_bound(m.utime);
      if (it != object->second.begin()) {
        --it;
        true_pose = &it->second;
        objects << it->first << "," << poseCells(it->second) << ",";
      }
    }
    if (!true_pose) objects << "," << kEmptyPose << ",";
    if (ok && true_pose) {
      const double position = (seen.translation() - true_pose->translation()).norm();
      const double angle =
          Eigen::AngleAxisd(seen.linear().transpose() * true_pose->linear()).angle() * kRadToDeg;
      objects << csvNumber(position) << "," << csvNumber(angle);
      ++result.compared;
      result.max_position_error_m = std::max(result.max_position_error_m, position);
      result.max_angle_error_deg = std::max(result.max_angle_error_deg, angle);
    } else {
      objects << ",";
    }
    objects << "\n";
    ++result.estimates;
  }
  return result;
}

}  // namespace jolt::logtool
