// jolt-viewer: watch a running group live, replay a run folder, or render it to an MP4.
// Usage: see jolt::viewer::viewerUsage() (docs/viewer.md). The logic is jolt::viewer::Viewer;
// this file opens the GLFW window and forwards its events.
#include <GLFW/glfw3.h>
#include <mujoco/mujoco.h>

#include <dlfcn.h>
#include <link.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/channels.h"
#include "jolt/viewer/offscreen.h"
#include "jolt/viewer/viewer.h"

namespace {

using jolt::viewer::Key;
using Clock = std::chrono::steady_clock;

#if defined(__SANITIZE_ADDRESS__)
// AddressSanitizer builds only. Mesa's DRI driver (swrast_dri.so under Xvfb) keeps allocations
// in its static data, and glfwTerminate unloads it; LeakSanitizer then reports them as leaks in
// an "<unknown module>", which no suppression can name (a 15-line GLFW program built with
// -fsanitize=address shows the same 128 + 2 x 56 B and 5323 B in 255 strdups; none when the
// driver stays loaded). Marking every loaded DRI driver RTLD_NODELETE keeps the reports of
// jolt's own leaks (issue 22 defect 7, README "Sanitizer builds").
int pinDriver(dl_phdr_info* info, size_t, void*) {
  const std::string path = info->dlpi_name != nullptr ? info->dlpi_name : "";
  if (path.find("/dri/") != std::string::npos) {
    dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
  }
  return 0;
}
void keepGlDriversLoaded() { dl_iterate_phdr(pinDriver, nullptr); }
#else
void keepGlDriversLoaded() {}
#endif

// The window refreshes at most this often (the renderer may be slower).
constexpr double kMaxFrameRate = 60.0;
constexpr double kFpsWindowSeconds = 1.0;

struct WindowState {
  jolt::viewer::Viewer* viewer = nullptr;
  bool left = false, right = false, middle = false;
  double x = 0, y = 0;
};

void onKey(GLFWwindow* window, int key, int, int action, int mods) {
  if (action == GLFW_RELEASE) return;
  auto* s = static_cast<WindowState*>(glfwGetWindowUserPointer(window));
  const bool shift = mods & GLFW_MOD_SHIFT;
  switch (key) {
    case GLFW_KEY_SPACE:
      s->viewer->onKey(Key::kPlayPause);
      break;
    case GLFW_KEY_RIGHT:
      s->viewer->onKey(shift ? Key::kSkipForward : Key::kStepForward);
      break;
    case GLFW_KEY_LEFT:
      s->viewer->onKey(shift ? Key::kSkipBack : Key::kStepBack);
      break;
    case GLFW_KEY_UP:
      s->viewer->onKey(Key::kFaster);
      break;
    case GLFW_KEY_DOWN:
      s->viewer->onKey(Key::kSlower);
      break;
    case GLFW_KEY_HOME:
      s->viewer->onKey(Key::kStart);
      break;
    case GLFW_KEY_END:
      s->viewer->onKey(Key::kEnd);
      break;
    case GLFW_KEY_RIGHT_BRACKET:
      s->viewer->onKey(Key::kNextCamera);
      break;
    case GLFW_KEY_LEFT_BRACKET:
      s->viewer->onKey(Key::kPreviousCamera);
      break;
    case GLFW_KEY_ESCAPE:
      s->viewer->onKey(Key::kFreeCamera);
      break;
    case GLFW_KEY_O:
      s->viewer->onKey(Key::kToggleOverlays);
      break;
    case GLFW_KEY_H:
      s->viewer->onKey(Key::kToggleHelp);
      break;
    case GLFW_KEY_Q:
      glfwSetWindowShouldClose(window, GLFW_TRUE);
      break;
    default:
      break;
  }
}

void onButton(GLFWwindow* window, int, int, int) {
  auto* s = static_cast<WindowState*>(glfwGetWindowUserPointer(window));
  s->left = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
  s->right = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
  s->middle = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
  glfwGetCursorPos(window, &s->x, &s->y);
}

void onCursor(GLFWwindow* window, double x, double y) {
  auto* s = static_cast<WindowState*>(glfwGetWindowUserPointer(window));
  const double dx = x - s->x, dy = y - s->y;
  s->x = x;
  s->y = y;
  if (!s->left && !s->right && !s->middle) return;
  int width = 0, height = 0;
  glfwGetWindowSize(window, &width, &height);
  const bool shift = glfwGetKey(window, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS ||
                     glfwGetKey(window, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
  s->viewer->onDrag(s->left, s->right, s->middle, shift, dx, dy, height);
}

void onScroll(GLFWwindow* window, double, double dy) {
  static_cast<WindowState*>(glfwGetWindowUserPointer(window))->viewer->onScroll(dy);
}

int renderVideo(const jolt::config::Node& root, const jolt::viewer::ViewerArgs& args) {
  std::signal(SIGPIPE, SIG_IGN);  // a dead ffmpeg is an error from fwrite, not a kill
  jolt::viewer::Viewer viewer(root, args, nullptr);
  const auto start = Clock::now();
  // A terminal gets one line updated in place per percent, a log file a line per 10 %.
  const bool terminal = isatty(fileno(stderr));
  const int64_t step = terminal ? 1 : 10;
  int64_t last_percent = -1;
  const int64_t frames = jolt::viewer::renderVideo(
      viewer.view(), *viewer.timeline(), args, [&](int64_t frame, int64_t total) {
        const int64_t percent = 100 * frame / total;
        if (percent / step == last_percent / step) return;
        last_percent = percent;
        const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
        std::fprintf(stderr, "%sjolt-viewer: video frame %lld/%lld (%lld%%), %.0f s left%s",
                     terminal ? "\r" : "", static_cast<long long>(frame),
                     static_cast<long long>(total), static_cast<long long>(percent),
                     elapsed / static_cast<double>(frame) * static_cast<double>(total - frame),
                     terminal ? "  " : "\n");
      });
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (terminal) std::fprintf(stderr, "\n");
  std::fprintf(stderr, "jolt-viewer: wrote %s: %lld frames at %d fps (%dx%d) in %.1f s\n",
               args.video.c_str(), static_cast<long long>(frames), args.fps, args.width,
               args.height, seconds);
  return 0;
}

int runWindow(const jolt::config::Node& root, const jolt::viewer::ViewerArgs& args) {
  std::unique_ptr<jolt::lcmio::Bus> bus;
  if (args.log.empty()) {
    bus = std::make_unique<jolt::lcmio::Bus>(
        args.lcm_url.empty() ? jolt::lcmio::urlFromConfig(root) : args.lcm_url,
        jolt::lcmio::allowRemoteFromConfig(root));
  }
  jolt::viewer::Viewer viewer(root, args, bus.get());
  if (!glfwInit()) {
    std::fprintf(stderr, "jolt-viewer: cannot initialise GLFW (no display? try xvfb-run)\n");
    return 1;
  }
  glfwWindowHint(GLFW_SAMPLES, 0);  // CPU renderers pay per sample (docs/sim.md)
  GLFWwindow* window = glfwCreateWindow(args.width, args.height, "jolt-viewer", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "jolt-viewer: cannot open a %dx%d window\n", args.width, args.height);
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(0);
  mjrContext context;
  mjr_defaultContext(&context);
  mjr_makeContext(viewer.view().model(), &context, mjFONTSCALE_150);
  jolt::viewer::useFastTextures(context);
  WindowState state;
  state.viewer = &viewer;
  glfwSetWindowUserPointer(window, &state);
  glfwSetKeyCallback(window, onKey);
  glfwSetMouseButtonCallback(window, onButton);
  glfwSetCursorPosCallback(window, onCursor);
  glfwSetScrollCallback(window, onScroll);

  const auto started = Clock::now();
  auto last = started, fps_start = started;
  int64_t frames = 0, fps_frames = 0;
  const auto frame_period = std::chrono::duration<double>(1.0 / kMaxFrameRate);
  while (!glfwWindowShouldClose(window)) {
    glfwPollEvents();
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last).count();
    last = now;
    int width = 0, height = 0;
    glfwGetFramebufferSize(window, &width, &height);
    if (width > 0 && height > 0) {
      viewer.frame(dt);
      mjr_setBuffer(mjFB_WINDOW, &context);
      const mjrRect viewport = {0, 0, width, height};
      viewer.render(viewport, context);
      if (!args.screenshot.empty() && (args.frames < 0 || frames + 1 >= args.frames)) {
        // The back buffer just drawn is what the window shows after the swap.
        std::vector<uint8_t> bottom_up(static_cast<size_t>(width) * height * 3), rgb;
        mjr_readPixels(bottom_up.data(), nullptr, viewport, &context);
        rgb.resize(bottom_up.size());
        const size_t row = static_cast<size_t>(width) * 3;
        for (int y = 0; y < height; ++y) {
          std::copy_n(bottom_up.data() + (height - 1 - y) * row, row, rgb.data() + y * row);
        }
        jolt::viewer::writePpm(args.screenshot, width, height, rgb);
        std::fprintf(stderr, "jolt-viewer: wrote %s (%dx%d)\n", args.screenshot.c_str(), width,
                     height);
        glfwSetWindowShouldClose(window, GLFW_TRUE);
      }
      glfwSwapBuffers(window);
      ++frames;
      ++fps_frames;
    }
    const double window_s = std::chrono::duration<double>(Clock::now() - fps_start).count();
    if (window_s >= kFpsWindowSeconds) {
      viewer.setFps(fps_frames / window_s);
      fps_frames = 0;
      fps_start = Clock::now();
    }
    if (args.frames > 0 && frames >= args.frames) break;
    const auto spent = Clock::now() - now;
    if (spent < frame_period) std::this_thread::sleep_for(frame_period - spent);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
  std::fprintf(stderr, "jolt-viewer: %lld frames in %.1f s (%.1f fps, capped at %.0f)\n",
               static_cast<long long>(frames), seconds, frames / std::max(seconds, 1e-9),
               kMaxFrameRate);
  const jolt::viewer::ViewState& shown = viewer.view().state();
  std::fprintf(stderr,
               "jolt-viewer: last ROBOT_STATE shown: sim time %.3f s, seq %lld; %lld rejected "
               "messages\n",
               shown.utime >= 0 ? 1e-6 * static_cast<double>(shown.utime) : -1.0,
               static_cast<long long>(shown.seq), static_cast<long long>(viewer.text().rejected));
  mjr_freeContext(&context);
  glfwDestroyWindow(window);
  keepGlDriversLoaded();
  glfwTerminate();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  jolt::viewer::ViewerArgs args;
  try {
    args = jolt::viewer::parseViewerArgs(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "jolt-viewer: %s\n%s", e.what(), jolt::viewer::viewerUsage().c_str());
    return 2;
  }
  if (args.help) {
    std::printf("%s", jolt::viewer::viewerUsage().c_str());
    return 0;
  }
  try {
    const jolt::config::Node root = jolt::config::loadFile(jolt::viewer::scenarioPath(args));
    return args.video.empty() ? runWindow(root, args) : renderVideo(root, args);
  } catch (const jolt::config::ConfigError& e) {
    std::fprintf(stderr, "jolt-viewer: bad config: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "jolt-viewer: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jolt-viewer: %s\n", e.what());
    return 1;
  }
}
