// Detection + pose per frame (grey conversion, apriltag detection, per-tag pose, object fusion
// with solvePnP) on rendered Panda-scene images of the box at 640x480 and 1280x720.
// Reports median and p99 [ms] per frame as counters (wall time, single-threaded detector unless
// the variant says otherwise).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "../../../tests/vision/render_util.h"
#include "jolt/config/config.h"
#include "jolt/vision/pipeline.h"
#include "jolt/vision/vision_config.h"

namespace {

using jolt::vision::test::SceneRenderer;

// Rendered once per resolution (rendering is not what is measured).
const jolt::sim::CameraImage& frame(int width, int height) {
  static SceneRenderer* renderer = nullptr;
  static std::vector<std::unique_ptr<jolt::sim::CameraImage>> cache;
  for (const auto& image : cache) {
    if (image->width == width && image->height == height) return *image;
  }
  if (!renderer) {
    renderer = new SceneRenderer(1280, 720);
    renderer->placeBox(jolt::vision::test::poseFrom({0.6, -0.1, 0.06}, 0, 0, 30));
  }
  cache.push_back(
      std::make_unique<jolt::sim::CameraImage>(renderer->render("cam_front", width, height)));
  return *cache.back();
}

void runFrames(benchmark::State& state, double decimate, int threads) {
  const int width = static_cast<int>(state.range(0));
  const int height = static_cast<int>(state.range(1));
  const jolt::sim::CameraImage& image = frame(width, height);
  jolt::vision::VisionConfig config = jolt::vision::parseVisionConfig(
      jolt::config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/vision_box.yaml"));
  config.pipeline.detector.decimate = decimate;
  config.pipeline.detector.threads = threads;
  jolt::vision::VisionPipeline pipeline(config.pipeline);
  const jolt::vision::PinholeCamera camera = jolt::vision::test::toCamera(image);
  const jolt::vision::ImageView view = jolt::vision::test::toView(image);
  std::vector<double> samples;
  int64_t utime = 0;
  int tags = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const jolt::vision::FrameResult result = pipeline.process(view, camera, utime += 33000);
    samples.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
    tags = result.objects.empty() ? 0 : result.objects[0].num_tags;
    benchmark::DoNotOptimize(result);
  }
  std::sort(samples.begin(), samples.end());
  if (!samples.empty()) {
    state.counters["median_ms"] = samples[samples.size() / 2];
    state.counters["p99_ms"] = samples[std::min(samples.size() - 1, samples.size() * 99 / 100)];
  }
  state.counters["tags"] = tags;
}

void BM_Frame(benchmark::State& state) { runFrames(state, 1.0, 1); }
void BM_FrameDecimate2(benchmark::State& state) { runFrames(state, 2.0, 1); }
void BM_FrameThreads2(benchmark::State& state) { runFrames(state, 1.0, 2); }

BENCHMARK(BM_Frame)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond)->MinTime(1);
BENCHMARK(BM_FrameDecimate2)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1);
BENCHMARK(BM_FrameThreads2)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1);

}  // namespace

BENCHMARK_MAIN();
