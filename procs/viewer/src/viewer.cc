#include "jolt/viewer/viewer.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "jolt/cli/arg_parser.h"
#include "jolt/lcmio/channels.h"
#include "jolt/logtool/log_files.h"
#include "jolt/viewer/offscreen.h"

namespace jolt::viewer {
namespace {

constexpr int kMaxSide = 4096;
constexpr int kMaxFps = 240;
constexpr double kSkipSeconds = 0.1;
// Messages queued per live channel between two frames (~1 s of a 1 kHz stream).
constexpr int kLiveQueueCapacity = 1000;

// The one declaration of the viewer's command line (parsing and usage come from it).
struct ViewerCommandLine {
  ViewerArgs args;
  bool free_camera = false;
  int frames = -1;
  cli::ArgParser parser{"jolt-viewer",
                        "a live group on LCM (--config) or a logged run (--log), in 3D"};

  ViewerCommandLine() {
    parser.option("--config", &args.config, "SCENARIO.yaml", "live group, or replay override");
    parser.option("--log", &args.log, "RUN", "replay a run folder or log file");
    parser.option("--video", &args.video, "OUT.mp4", "render the run offscreen into an MP4");
    parser.option("--camera", &args.camera, "NAME", "view through a scene camera");
    parser.flag("--free", &free_camera, "free camera (default)");
    parser.exclusive({"--camera", "--free"});
    parser.option("--width", &args.width, "W", "image width [px]", cli::Between(16, kMaxSide));
    parser.option("--height", &args.height, "H", "image height [px]", cli::Between(16, kMaxSide));
    parser.option("--fps", &args.fps, "F", "frames per second", cli::Between(1, kMaxFps));
    parser.option("--speed", &args.speed, "S", "replay speed in sim time",
                  cli::Between(Playback::kMinSpeed, Playback::kMaxSpeed));
    parser.option("--start", &args.start_s, "S", "replay: first sim time shown [s]",
                  cli::AtLeast(0.0));
    parser.flag("--paused", &args.paused, "start paused");
    parser.flag("--no-overlays", &overlays_off, "draw the scene only");
    parser.option("--lcm-url", &args.lcm_url, "URL", "LCM URL");
    parser.option("--screenshot", &args.screenshot, "FILE.ppm", "save a frame, then exit");
    parser.option("--frames", &frames, "N", "stop after N frames", cli::AtLeast(1));
  }
  bool overlays_off = false;
};

}  // namespace

std::string viewerUsage() { return ViewerCommandLine().parser.usage(); }

ViewerArgs parseViewerArgs(int argc, const char* const* argv) {
  ViewerCommandLine line;
  line.parser.parse(argc, argv);
  ViewerArgs args = line.args;
  args.help = line.parser.helpRequested();
  if (line.free_camera) args.camera.clear();
  args.overlays = !line.overlays_off;
  args.frames = line.frames;
  const bool sized = line.parser.given("--width") || line.parser.given("--height");
  if (args.help) return args;
  if (args.config.empty() && args.log.empty()) {
    throw std::invalid_argument("give --config SCENARIO.yaml (live) or --log RUN (replay)");
  }
  if (!args.video.empty() && args.log.empty()) {
    throw std::invalid_argument("--video renders a run: give --log RUN");
  }
  if (!args.video.empty() && !sized) {
    args.width = kVideoWidth;
    args.height = kVideoHeight;
  }
  if (!args.video.empty() && (args.width % 2 || args.height % 2)) {
    throw std::invalid_argument("--video: width and height must be even (yuv420p), got " +
                                std::to_string(args.width) + "x" + std::to_string(args.height));
  }
  return args;
}

std::string scenarioPath(const ViewerArgs& args) {
  if (!args.config.empty()) return args.config;
  const std::filesystem::path log(args.log);
  const std::filesystem::path folder = std::filesystem::is_directory(log) ? log : log.parent_path();
  const std::filesystem::path config = folder / "config.yaml";
  if (!std::filesystem::exists(config)) {
    throw std::runtime_error("no " + config.string() +
                             " (the run's scenario snapshot): give --config SCENARIO.yaml");
  }
  return config.string();
}

Viewer::Viewer(const config::Node& root, const ViewerArgs& args, lcmio::Bus* bus)
    : view_(root), bus_(bus) {
  if (!args.camera.empty() && !view_.useCamera(args.camera)) {
    std::string known;
    for (int c = 0; c < view_.model()->ncam; ++c) {
      const char* name = mj_id2name(view_.model(), mjOBJ_CAMERA, c);
      known += std::string(known.empty() ? "" : ", ") + (name ? name : "?");
    }
    throw std::invalid_argument("--camera: the scene has no camera '" + args.camera +
                                "' (cameras: " + (known.empty() ? "none" : known) + ")");
  }
  view_.setOverlays(args.overlays);
  if (!args.log.empty()) {
    timeline_ = std::make_unique<LogTimeline>(
        LogTimeline::load(logtool::resolveLogFiles(args.log), view_.numJoints()));
    playback_ = std::make_unique<Playback>(timeline_->startUtime(), timeline_->endUtime());
    playback_->setSpeed(args.speed);
    if (args.start_s >= 0) {
      playback_->seek(timeline_->startUtime() + static_cast<int64_t>(args.start_s * 1e6));
    }
    if (args.paused) playback_->pause();
    source_ = args.log;
  } else {
    if (!bus_) throw std::invalid_argument("live viewing needs an LCM bus");
    feed_ = std::make_unique<StateFeed>(view_.numJoints());
    subscribe(root);
    source_ = bus_->url();
  }
}

void Viewer::subscribe(const config::Node& root) {
  // Raw subscriptions with a deep queue: a lock-step group publishes states faster than the
  // window draws, and LCM drops the newest message of a full queue (the default holds 30).
  auto on = [this](const std::string& channel, auto tag, const char* kind) {
    using Msg = decltype(tag);
    bus_->subscribeRaw(
        channel,
        [this, kind](const void* data, int size, const lcmio::ReceiveInfo&) {
          Msg msg{};
          if (msg.decode(data, 0, size) != size) {
            ++undecodable_;
            last_undecodable_ = kind;
            return;
          }
          feed_->apply(msg);
        },
        kLiveQueueCapacity);
  };
  on(lcmio::channel(root, "ROBOT_STATE"), jolt_msgs::robot_state_t{}, "robot_state_t");
  on(lcmio::channel(root, "SIM_TRUTH"), jolt_msgs::sim_truth_t{}, "sim_truth_t");
  on(lcmio::channel(root, "CONTROL_STATUS"), jolt_msgs::control_status_t{}, "control_status_t");
  on(lcmio::channel(root, "OBJECT_POSE"), jolt_msgs::object_pose_t{}, "object_pose_t");
  on(lcmio::channel(root, "IMPACT_EVENT"), jolt_msgs::impact_event_t{}, "impact_event_t");
}

void Viewer::frame(double wall_seconds) {
  if (timeline_) {
    playback_->advance(wall_seconds);
    view_.setState(timeline_->stateAt(playback_->time()));
  } else {
    bus_->handlePending();
    view_.setState(feed_->state());
  }
  view_.updateScene();
}

PlaybackText Viewer::text() const {
  PlaybackText text;
  text.replay = timeline_ != nullptr;
  text.source = source_;
  text.fps = fps_;
  if (timeline_) {
    text.playing = playback_->playing();
    text.speed = playback_->speed();
    text.start_s = 1e-6 * static_cast<double>(playback_->start());
    text.end_s = 1e-6 * static_cast<double>(playback_->end());
    text.rejected = timeline_->rejected();
  } else {
    text.rejected = feed_->rejected() + undecodable_;
  }
  return text;
}

void Viewer::render(const mjrRect& viewport, const mjrContext& context) {
  view_.render(viewport, context, text());
}

void Viewer::onKey(Key key) {
  switch (key) {
    case Key::kNextCamera:
      view_.nextCamera(+1);
      return;
    case Key::kPreviousCamera:
      view_.nextCamera(-1);
      return;
    case Key::kFreeCamera:
      view_.useFreeCamera();
      return;
    case Key::kToggleOverlays:
      view_.setOverlays(!view_.overlays());
      return;
    case Key::kToggleHelp:
      help_ = !help_;
      view_.setHelp(help_);
      return;
    default:
      break;
  }
  if (!playback_) return;  // the rest controls the replay clock
  switch (key) {
    case Key::kPlayPause:
      playback_->togglePause();
      break;
    case Key::kStepForward:
      playback_->pause();
      playback_->seek(timeline_->stepFrom(playback_->time(), +1));
      break;
    case Key::kStepBack:
      playback_->pause();
      playback_->seek(timeline_->stepFrom(playback_->time(), -1));
      break;
    case Key::kSkipForward:
      playback_->seekBy(kSkipSeconds);
      break;
    case Key::kSkipBack:
      playback_->seekBy(-kSkipSeconds);
      break;
    case Key::kFaster:
      playback_->faster();
      break;
    case Key::kSlower:
      playback_->slower();
      break;
    case Key::kStart:
      playback_->seek(playback_->start());
      break;
    case Key::kEnd:
      playback_->seek(playback_->end());
      break;
    default:
      break;
  }
}

void Viewer::onDrag(bool left, bool right, bool middle, bool shift, double dx, double dy,
                    int height) {
  mjtMouse action = mjMOUSE_NONE;
  if (right) {
    action = shift ? mjMOUSE_MOVE_H : mjMOUSE_MOVE_V;
  } else if (left) {
    action = shift ? mjMOUSE_ROTATE_H : mjMOUSE_ROTATE_V;
  } else if (middle) {
    action = mjMOUSE_ZOOM;
  }
  if (action != mjMOUSE_NONE) view_.moveCamera(action, dx, dy, height);
}

int64_t renderVideo(SceneView& view, const LogTimeline& timeline, const ViewerArgs& args,
                    const std::function<void(int64_t, int64_t)>& progress) {
  const int64_t start = timeline.startUtime();
  const double duration = 1e-6 * static_cast<double>(timeline.endUtime() - start);
  const int64_t frames = std::max<int64_t>(1, std::llround(duration * args.fps));
  OffscreenContext offscreen(view.model(), args.width, args.height);
  // ffmpeg reads raw RGB frames from its standard input; the arguments are ours, the output
  // path is quoted for the shell.
  std::string quoted = "'";
  for (char c : args.video) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const std::string command =
      "ffmpeg -hide_banner -loglevel error -nostdin -y -f rawvideo -pix_fmt rgb24 -s " +
      std::to_string(args.width) + "x" + std::to_string(args.height) + " -framerate " +
      std::to_string(args.fps) +
      " -i - -c:v libx264 -preset veryfast -crf 23 -pix_fmt yuv420p -movflags +faststart " + quoted;
  FILE* pipe = popen(command.c_str(), "w");
  if (!pipe) throw std::runtime_error("cannot start ffmpeg (install Debian's ffmpeg: tools/setup)");
  PlaybackText text;
  text.replay = true;
  text.playing = true;
  text.speed = 1.0;
  text.start_s = 1e-6 * static_cast<double>(start);
  text.end_s = 1e-6 * static_cast<double>(timeline.endUtime());
  text.source = args.log;
  bool write_failed = false;
  for (int64_t k = 0; k < frames && !write_failed; ++k) {
    // Frame k shows sim time start + k / fps (the state at or before it).
    const int64_t t = start + static_cast<int64_t>(std::llround(1e6 * k / args.fps));
    view.setState(timeline.stateAt(t));
    text.rejected = timeline.rejected();
    const std::vector<uint8_t>& rgb = offscreen.render(view, text);
    write_failed = std::fwrite(rgb.data(), 1, rgb.size(), pipe) != rgb.size();
    if (progress) progress(k + 1, frames);
  }
  const int status = pclose(pipe);
  if (write_failed || status != 0) {
    throw std::runtime_error("ffmpeg failed writing " + args.video + " (exit status " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status) +
                             ")");
  }
  return frames;
}

}  // namespace jolt::viewer
