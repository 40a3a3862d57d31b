// The pipeline service the XML-RPC fuzz targets drive (fuzz_xmlrpc: the request handler;
// fuzz_transport: the HTTP transport in front of it): the simulated rig's pipeline on the duck.
//
// The rig's two cameras render once (at start-up, one Steps 1-7 cycle on the protocol's scene of
// the duck) and replay those frames afterwards, so a valid `capture` or `estimate` costs its
// pipeline steps, not a ray-traced render. The service is remade every kCallsPerService calls, so
// sessions, captures and the ground-truth journal stay bounded however long the fuzzer runs.
#ifndef DLPPF_FUZZ_SERVICE_HARNESS_H_
#define DLPPF_FUZZ_SERVICE_HARNESS_H_

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "datasets/objects/catalogue.h"
#include "fuzz/fuzz_util.h"
#include "src/ppf/estimator.h"
#include "src/server/rigs.h"
#include "src/server/service.h"
#include "src/sim/sensors.h"

namespace dlppf {
namespace fuzz {

constexpr int kCallsPerService = 64;

// A camera that captures once from `inner` and replays that frame.
class ReplayOnceCamera : public Camera {
 public:
  explicit ReplayOnceCamera(Camera* inner) : inner_(inner) {}
  RgbdFrame Capture() override {
    if (!frame_) frame_ = inner_->Capture();
    return *frame_;
  }
  std::string Name() const override { return inner_->Name(); }

 private:
  Camera* inner_;
  std::optional<RgbdFrame> frame_;
};

struct ServiceHarness {
  std::string dir;
  std::unique_ptr<SimulatedRig> rig;
  std::unique_ptr<ReplayOnceCamera> top, hand;
  std::unique_ptr<PoseEstimator> estimator;
  std::unique_ptr<HybridPipeline> pipeline;
  std::unique_ptr<ServerRig> server_rig;
  std::unique_ptr<PipelineService> service;
  int calls = 0;
  int services = 0;

  explicit ServiceHarness(const std::string& name) {
    dir = fuzz::ScratchDir() + "/" + name;
    std::filesystem::remove_all(dir);
    ExportCatalogue(dir, CatalogueOptions(), {3});
    SimRigOptions ro;
    ro.seed = 3;
    rig = std::make_unique<SimulatedRig>(ro);
    SimScenario scenario;
    scenario.objects = {3};
    // The protocol's scene of the duck, set once; the replaying rig below prepares nothing.
    MakeSimServerRig(rig.get(), scenario)->PrepareCapture(0);
    top = std::make_unique<ReplayOnceCamera>(&rig->top_camera());
    hand = std::make_unique<ReplayOnceCamera>(&rig->hand_camera());
    estimator = MakePoseEstimator("ppf", dir + "/models");
    RigCalibration cal = NominalCalibration(ro.layout);
    pipeline = std::make_unique<HybridPipeline>(
        &rig->robot(), top.get(), hand.get(), estimator.get(),
        DiametersFromModelsInfo(dir + "/models/models_info.json"), cal, PipelineOptions());
    // Steps 1-7 once, so that both cameras render (and cache) the views a real cycle sees: the top
    // view, and the hand view 200 mm above the duck.
    pipeline->CaptureTop();
    const Eigen::Vector2d c = RcVisardColor().Project(ro.layout.T_base_cam_top.inverse() *
                                                      rig->TrueT_base_obj(0).translation());
    const TargetLocation location = pipeline->Locate(BoxQuery{c.x(), c.y(), 180.0});
    const MovePlan plan = pipeline->PlanMove(location);
    if (!location.ok || !plan.ok) std::abort();
    pipeline->Move(plan);
    pipeline->Estimate(3, plan.A_base);
    server_rig = MakePassiveServerRig("fuzz");
    Renew();
  }

  void Renew() {
    service.reset();
    const std::string out = dir + "/out";
    std::filesystem::remove_all(out);
    ServiceOptions so;
    so.out_dir = out;
    so.max_sessions = 8;
    so.keep_top_images = 8;
    // Inputs come from many sessions at once: a capture meets another session's lease all the time.
    // A short lease and no wait keep every input fast (a 60 s wait behind the holder was the first
    // "timeout" the fuzzer found); the waiting itself is tested in tests/server/lease_test.cc.
    so.lease_timeout_s = 0.1;
    so.lease_wait_s = 0.05;
    // The `shutdown` method would stop fuzz_transport's server for every later input: refused here
    // (the method's refusal is then what is fuzzed); the harness stops it with RequestShutdown.
    so.allow_remote_shutdown = false;
    service = std::make_unique<PipelineService>(pipeline.get(), server_rig.get(), so);
    ++services;
  }

  std::string Call(const std::string& xml) {
    if (++calls % kCallsPerService == 0) Renew();
    return service->HandleXml(xml);
  }
};

}  // namespace fuzz
}  // namespace dlppf

#endif  // DLPPF_FUZZ_SERVICE_HARNESS_H_
