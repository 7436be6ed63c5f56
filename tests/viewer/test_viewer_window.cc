// The demo scenario (configs/panda_reach.yaml) launched in lock-step for 10 s with
// `tools/launch --video`, then:
//  - the MP4 it wrote decodes (ffprobe) to exactly 10 s x 30 fps frames;
//  - the real jolt-viewer window (GLFW under Xvfb) replaying the run shows the arm in two logged
//    configurations (the pixels in the arm's region differ) and the task-target marker in its
//    colour where the logged reference projects;
//  - a live window started before a lock-step group follows it to its last state.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "jolt/logtool/log_files.h"
#include "jolt/test_assets/launch.h"
#include "jolt/test_assets/time_factor.h"
#include "jolt/viewer/offscreen.h"
#include "jolt/viewer/scene_view.h"
#include "jolt/viewer/timeline.h"
#include "jolt/viewer/viewer.h"

namespace jolt::viewer {
namespace {

namespace fs = std::filesystem;

constexpr double kDurationS = 10.0;
constexpr int kFps = 30;  // tools/launch --video's default

std::string run(const std::string& command) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return output;
  char buffer[512];
  while (fgets(buffer, sizeof(buffer), pipe)) output += buffer;
  pclose(pipe);
  return output;
}

class ViewerWindow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    launch_ = new test_assets::LaunchResult(
        test_assets::launchScenario(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml",
                                    "viewer_demo", kDurationS, "--video --no-judge"));
  }
  static void TearDownTestSuite() {
    delete launch_;
    launch_ = nullptr;
  }
  static test_assets::LaunchResult* launch_;
};
test_assets::LaunchResult* ViewerWindow::launch_ = nullptr;

TEST_F(ViewerWindow, LaunchVideoWritesTheRunAsAnMp4OfTheRightFrameCount) {
  ASSERT_EQ(launch_->exit_status, 0) << "see " << launch_->folder << ".out";
  const fs::path video = launch_->folder / "video.mp4";
  ASSERT_TRUE(fs::exists(video)) << "see " << launch_->folder << ".out";
  const std::string probe =
      run("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
          "stream=nb_read_frames,width,height,codec_name -of default=nw=1 " +
          video.string());
  EXPECT_NE(probe.find("nb_read_frames=" + std::to_string(static_cast<int>(kDurationS * kFps))),
            std::string::npos)
      << probe;
  EXPECT_NE(probe.find("codec_name=h264"), std::string::npos) << probe;
  EXPECT_NE(probe.find("width=" + std::to_string(kVideoWidth)), std::string::npos) << probe;
}

// Pixels of flat magenta (kTargetColor) within 5 px of `at` in a top-first RGB image.
constexpr int kMinMarkerPixels = 20;
int countMagenta(const std::vector<uint8_t>& image, int width, const Eigen::Vector2d& at) {
  int count = 0;
  for (int y = static_cast<int>(at.y()) - 5; y <= static_cast<int>(at.y()) + 5; ++y) {
    for (int x = static_cast<int>(at.x()) - 5; x <= static_cast<int>(at.x()) + 5; ++x) {
      const uint8_t* p = image.data() + 3 * (static_cast<size_t>(y) * width + x);
      count += p[0] == 255 && p[1] == 0 && p[2] == 255;
    }
  }
  return count;
}

// Window screenshot of the replay paused at sim time `t` [s].
std::vector<uint8_t> windowAt(const fs::path& folder, double t, int* width, int* height) {
  const fs::path shot = folder / ("window_" + std::to_string(static_cast<int>(t * 1000)) + ".ppm");
  fs::remove(shot);
  const std::string output =
      run("xvfb-run -a -s '-screen 0 1280x720x24' " + std::string(JOLT_BINARY_DIR) +
          "/bin/jolt-viewer --log " + folder.string() + " --paused --start " + std::to_string(t) +
          " --screenshot " + shot.string());
  EXPECT_TRUE(fs::exists(shot)) << output;
  if (!fs::exists(shot)) return {};
  return readPpm(shot.string(), width, height);
}

TEST_F(ViewerWindow, ShowsTheArmInTwoLoggedConfigurationsAndTheTargetMarker) {
  ASSERT_EQ(launch_->exit_status, 0) << "see " << launch_->folder << ".out";
  const config::Node root = config::loadFile((launch_->folder / "config.yaml").string());
  SceneView view(root);
  const LogTimeline timeline =
      LogTimeline::load(logtool::resolveLogFiles(launch_->folder.string()), view.numJoints());
  const int w = kWindowWidth, h = kWindowHeight;  // the window's default size

  // A logged instant whose pose-task reference is in view, outside the obstacle sphere (not
  // behind its translucent surface) and not hidden by the arm, which tracks it closely: the
  // first one whose marker the offscreen renderer of the same view shows unoccluded (the window
  // must then show it too).
  const Eigen::Vector3d sphere(0.45, -0.1, 0.45);
  OffscreenContext offscreen(view.model(), w, h);
  double t_target = -1;
  Eigen::Vector2d marker;
  for (double t = 0.5; t < kDurationS && t_target < 0; t += 0.25) {
    const ViewState state = timeline.stateAt(static_cast<int64_t>(t * 1e6));
    if (state.targets.empty()) continue;
    const Eigen::Vector3d target = state.targets[0].pose.position;
    if ((target - sphere).norm() < 0.12) continue;
    view.setState(state);
    const std::vector<uint8_t>& image = offscreen.render(view, PlaybackText{});
    const auto pixel = view.project(target, w, h);
    if (!pixel || pixel->x() < 20 || pixel->y() < 20 || pixel->x() > w - 20 ||
        pixel->y() > h - 20) {
      continue;
    }
    if (countMagenta(image, w, *pixel) >= kMinMarkerPixels) {
      t_target = t;
      marker = *pixel;
    }
  }
  ASSERT_GT(t_target, 0) << "no logged instant shows the target marker";
  const double t_other = t_target > kDurationS / 2 ? 1.0 : kDurationS - 1.0;

  int width_a = 0, height_a = 0, width_b = 0, height_b = 0;
  const std::vector<uint8_t> a = windowAt(launch_->folder, t_target, &width_a, &height_a);
  const std::vector<uint8_t> b = windowAt(launch_->folder, t_other, &width_b, &height_b);
  ASSERT_EQ(width_a, w);
  ASSERT_EQ(height_a, h);
  ASSERT_EQ(width_b, w);
  ASSERT_EQ(a.size(), b.size());

  // The marker in the window: flat magenta (kTargetColor) around the projected reference.
  const int magenta = countMagenta(a, w, marker);
  EXPECT_GE(magenta, kMinMarkerPixels)
      << "at t = " << t_target << " s, pixel " << marker.transpose();

  // The arm's region in both configurations: pixels differ there.
  Eigen::AlignedBox2d region;
  for (double t : {t_target, t_other}) {
    view.setState(timeline.stateAt(static_cast<int64_t>(t * 1e6)));
    view.updateScene();
    for (const Eigen::Vector3d& p : view.robotBodyPositions()) {
      if (const auto pixel = view.project(p, w, h)) region.extend(*pixel);
    }
  }
  double difference = 0;
  int pixels = 0;
  for (int y = std::max(0, static_cast<int>(region.min().y()));
       y < std::min(h, static_cast<int>(region.max().y())); ++y) {
    for (int x = std::max(0, static_cast<int>(region.min().x()));
         x < std::min(w, static_cast<int>(region.max().x())); ++x) {
      const size_t i = 3 * (static_cast<size_t>(y) * w + x);
      for (int c = 0; c < 3; ++c) difference += std::abs(int{a[i + c]} - int{b[i + c]});
      ++pixels;
    }
  }
  ASSERT_GT(pixels, 2000) << region.min().transpose() << " - " << region.max().transpose();
  EXPECT_GT(difference / (3.0 * pixels), 5.0)
      << "t = " << t_target << " s vs " << t_other << " s, region " << region.min().transpose()
      << " - " << region.max().transpose();
  std::printf(
      "window %dx%d: marker at (%.0f, %.0f) t = %.2f s, %d magenta px; arm region %d px, "
      "mean |difference| %.1f per channel vs t = %.2f s\n",
      w, h, marker.x(), marker.y(), t_target, magenta, pixels, difference / (3.0 * pixels),
      t_other);
}

// Live: the window started before a lock-step group follows it to its end (the last state it
// showed is the run's last), with no message rejected. Regression: with LCM's default queue of
// 30 messages per subscription the newest states of a lock-step burst were dropped and the
// window stopped at 2.979 s of a 3 s run (memq:// does not drop, so only UDP shows it).
TEST(ViewerLive, FollowsARunningGroupToItsLastState) {
  const fs::path log = fs::path(JOLT_BINARY_DIR) / "test-runs" / "viewer_live.out";
  fs::create_directories(log.parent_path());
  constexpr double kRunS = 3.0;
  // At most 60 frames/s: 300 frames outlast the launch (~1-2 s start-up, the run, the stop);
  // a sanitizer build's launch takes up to 4x longer (test_assets/time_factor.h).
  const int frames = 300 * test_assets::kTestTimeFactor;
  std::thread viewer([&] {
    run("xvfb-run -a -s '-screen 0 1280x720x24' " + std::string(JOLT_BINARY_DIR) +
        "/bin/jolt-viewer --config " + std::string(JOLT_SOURCE_DIR) +
        "/configs/panda_reach.yaml --frames " + std::to_string(frames) + " > " + log.string() +
        " 2>&1");
  });
  std::this_thread::sleep_for(test_assets::kTestTimeFactor * std::chrono::seconds(1));
  const test_assets::LaunchResult group =
      test_assets::launchScenario(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml",
                                  "viewer_live_group", kRunS, "--no-judge");
  viewer.join();
  ASSERT_EQ(group.exit_status, 0);
  std::ifstream in(log);
  const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  double sim_time = -1;
  long long seq = -1, rejected = -1;
  const size_t at = output.find("last ROBOT_STATE shown:");
  ASSERT_NE(at, std::string::npos) << output;
  ASSERT_EQ(std::sscanf(output.c_str() + at,
                        "last ROBOT_STATE shown: sim time %lf s, seq %lld; %lld rejected",
                        &sim_time, &seq, &rejected),
            3)
      << output;
  EXPECT_NEAR(sim_time, kRunS, 0.01) << output;
  EXPECT_EQ(seq, static_cast<long long>(kRunS * 1000)) << output;
  EXPECT_EQ(rejected, 0) << output;
}

}  // namespace
}  // namespace jolt::viewer
