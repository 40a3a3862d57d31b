// Simulator throughput (Google Benchmark): RGB-D frames of the turntable scene with one object.
//  - BM_RenderRgbd640: one 640x480 render (RGB + Z + labels) plus the D435 640x480 stereo model
//    (noise, shadows towards the second imager): a full simulated D435 frame.
//  - BM_RenderDepthOnly640: the geometry pass alone; BM_StereoModel640: the sensor model alone.
//  - BM_HandCapture320: the paper's eye-in-hand capture (640x480 RGB + 320x240 depth, registered).
// Peer: none in the same run (no other renderer is packaged); the target is >= 50 frames/s.
#include <benchmark/benchmark.h>

#include "src/rig/sim_rig.h"
#include "src/sim/renderer.h"
#include "src/sim/sensors.h"

namespace dlppf {
namespace {

struct Fixture {
  SimWorld world;
  Pose T_base_cam;
  Fixture() : world(RigLayout{}, 2.0) {
    world.AddObject(2, MakePose(Eigen::Matrix3d::Identity(), {0, 0, 84.5}), true, 0);
    T_base_cam = LookAt({600 - 500, 0, 169 + 20 + 700}, {600, 0, 100}, {1, 0, 0});
    world.scene().Commit();
  }
};

Fixture& Shared() {
  static Fixture f;
  return f;
}

void BM_RenderRgbd640(benchmark::State& state) {
  Fixture& f = Shared();
  const StereoDepthModel model = D435Depth(D435Mode::k640x480);
  RenderOptions o;
  o.threads = static_cast<int>(state.range(0));
  uint64_t seed = 0;
  for (auto _ : state) {
    const RenderedFrame frame = Render(f.world.scene(), model.intrinsics, f.T_base_cam, o);
    const SensorDepth depth = ApplyStereoModel(frame, f.world.scene(), model, ++seed, o.threads);
    benchmark::DoNotOptimize(depth.depth.data.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderRgbd640)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderDepthOnly640(benchmark::State& state) {
  Fixture& f = Shared();
  const StereoDepthModel model = D435Depth(D435Mode::k640x480);
  RenderOptions o;
  o.render_rgb = false;
  o.threads = 2;
  for (auto _ : state) {
    const RenderedFrame frame = Render(f.world.scene(), model.intrinsics, f.T_base_cam, o);
    benchmark::DoNotOptimize(frame.depth.data.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderDepthOnly640)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StereoModel640(benchmark::State& state) {
  Fixture& f = Shared();
  const StereoDepthModel model = D435Depth(D435Mode::k640x480);
  RenderOptions o;
  o.render_rgb = false;
  o.threads = 2;
  const RenderedFrame frame = Render(f.world.scene(), model.intrinsics, f.T_base_cam, o);
  uint64_t seed = 0;
  for (auto _ : state) {
    const SensorDepth depth = ApplyStereoModel(frame, f.world.scene(), model, ++seed, 2);
    benchmark::DoNotOptimize(depth.depth.data.data());
  }
}
BENCHMARK(BM_StereoModel640)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HandCapture320(benchmark::State& state) {
  Fixture& f = Shared();
  SimStereoCamera cam("hand", &f.world, D435Depth(D435Mode::k320x240), 2, [&]() { return f.T_base_cam; });
  uint64_t seed = 0;
  for (auto _ : state) {
    cam.SetSeed(++seed);
    const RgbdFrame frame = cam.Capture();
    benchmark::DoNotOptimize(frame.depth.data.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HandCapture320)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace dlppf

BENCHMARK_MAIN();
