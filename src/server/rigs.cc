#include "src/server/rigs.h"

#include <set>

#include "src/core/error.h"

namespace dlppf {

std::string SimScenario::Check() const {
  if (objects.empty()) return "objects: at least one";
  std::set<int> seen;
  for (int id : objects) {
    if (id < 1 || id > 9) return "objects: ids must be in 1..9, got " + std::to_string(id);
    if (!seen.insert(id).second) return "objects: duplicate id " + std::to_string(id);
  }
  if (!(step_deg > 0 && step_deg <= 360)) return "step_deg must be in (0, 360]";
  if (occluders < 0 || occluders > 4) return "occluders must be in [0, 4]";
  return "";
}

namespace {

class SimServerRig : public ServerRig {
 public:
  SimServerRig(SimulatedRig* rig, SimScenario s) : rig_(rig), s_(std::move(s)) {}
  std::string Name() const override { return "sim"; }
  void PrepareCapture(int k) override {
    const int n = static_cast<int>(s_.objects.size());
    placed_ = rig_->SetTurntableScene(s_.objects[k % n], s_.occluders, (k / n) * s_.step_deg);
  }
  std::vector<CaptureTruth> Truth() const override {
    std::vector<CaptureTruth> t;
    for (const SimWorld::PlacedObject& o : placed_) t.push_back({o.obj_id, o.gt_index == 0, rig_->TrueT_base_obj(o.gt_index)});
    return t;
  }

 private:
  SimulatedRig* rig_;
  SimScenario s_;
  std::vector<SimWorld::PlacedObject> placed_;
};

class PassiveServerRig : public ServerRig {
 public:
  explicit PassiveServerRig(std::string name) : name_(std::move(name)) {}
  std::string Name() const override { return name_; }
  void PrepareCapture(int) override {}
  std::vector<CaptureTruth> Truth() const override { return {}; }

 private:
  std::string name_;
};

}  // namespace

std::unique_ptr<ServerRig> MakeSimServerRig(SimulatedRig* rig, SimScenario scenario) {
  if (const std::string e = scenario.Check(); !e.empty()) ThrowError("", "scenario", e);
  Require(rig != nullptr, "", "rig", "a simulated rig is required");
  return std::make_unique<SimServerRig>(rig, std::move(scenario));
}

std::unique_ptr<ServerRig> MakePassiveServerRig(std::string name) { return std::make_unique<PassiveServerRig>(std::move(name)); }

}  // namespace dlppf
