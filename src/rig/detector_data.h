// Training data for the 2D detector (Le et al., Sections 3.1 and 4.1): top-view rc_visard colour images
// of random subsets of an object set (Table 1's nine by default) on the turntable and the table, with domain randomisation
// (lighting, table texture, clutter, turntable angle), written as a BOP train_pbr-style split with
// amodal and visible masks and GT info.
#ifndef DLPPF_SRC_RIG_DETECTOR_DATA_H_
#define DLPPF_SRC_RIG_DETECTOR_DATA_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "datasets/objects/catalogue.h"
#include "src/rig/protocol.h"

namespace dlppf {

struct DetectorDataOptions {
  std::string object_set = "paper";  // the objects shown and labelled ("paper" or "lmo")
  // Objects beyond the set's protocol ones, shown and labelled in the random subsets (not in the
  // protocol's scenes or the held-out split): the paper set's banana (Table 6's grasp object, class 10
  // as in the catalogue export: kBananaId), so that one detector serves the sweep and the grasp trials.
  std::vector<int> extra_objects;
  int images = 1000;
  int images_per_world = 25;   // a new world (clutter, table texture) every this many images
  int min_objects = 1, max_objects = 6;
  double scale = 0.5;          // of the rc_visard's 1280 x 960 colour image (0.5: 640 x 480)
  int heldout_steps = 12;      // the held-out split: the turntable protocol's top view, one repeat ...
  int heldout_occluders = 3;   // ... with up to this many occluders (0: no held-out split)
  // This fraction of the training images is laid out as the turntable protocol lays out its scenes
  // (PlaceTurntableScene: a target upright at the disc's centre, 0-3 occluders around it) with seeds of
  // their own, the rest as random subsets; both with the randomised worlds and lights.
  double protocol_fraction = 0.3;
  uint64_t seed = 1;
  std::string Check() const;
};

// Writes `out_dir`/train_pbr/000000..., models/ (the object set's objects) and, unless heldout_occluders < 0,
// `out_dir`/heldout (a turntable dataset: test_top with its targets). Built in `out_dir`.partial, then
// renamed. Deterministic for a seed.
void WriteDetectorTrainingSet(const std::string& out_dir, const DetectorDataOptions& options,
                              const std::function<void(const ProtocolProgress&)>& progress = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_RIG_DETECTOR_DATA_H_
