// OoIDH (Le et al., Section 3.3): the detections of one top-view image sorted and grouped by class id,
// the instances of each class counted, and the pose query list the pipeline works through (one query
// per detected instance). Deterministic whatever order the network emits its detections in.
#ifndef DLPPF_SRC_DETECT_OOIDH_H_
#define DLPPF_SRC_DETECT_OOIDH_H_

#include <array>
#include <map>
#include <vector>

#include "datasets/results.h"

namespace dlppf {

struct PoseQuery {
  int query_id = 0;        // position in the list
  int obj_id = 0;          // class id
  int instance = 0;        // index among the detections of its class (best score first)
  double score = 0.0;
  std::array<double, 4> bbox{0, 0, 0, 0};  // [x, y, w, h], px
  double u = 0.0, v = 0.0;                 // the box centre, px (eq. 2's pixel)
};

struct OoidhResult {
  std::map<int, int> count_per_class;   // obj_id -> instances
  std::vector<PoseQuery> queries;       // by class id, then score (descending), then box position
};

// Groups `detections` (one image) by class; `allowed` (empty: all) restricts the classes queried.
OoidhResult BuildQueryList(const std::vector<Detection2D>& detections, const std::vector<int>& allowed = {});

}  // namespace dlppf

#endif  // DLPPF_SRC_DETECT_OOIDH_H_
