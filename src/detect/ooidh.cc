#include "src/detect/ooidh.h"

#include <algorithm>
#include <tuple>

namespace dlppf {

OoidhResult BuildQueryList(const std::vector<Detection2D>& detections, const std::vector<int>& allowed) {
  std::vector<const Detection2D*> d;
  for (const Detection2D& x : detections)
    if (allowed.empty() || std::find(allowed.begin(), allowed.end(), x.category_id) != allowed.end()) d.push_back(&x);
  // A total order: class, score (descending), then the box (a tie-break independent of input order).
  std::sort(d.begin(), d.end(), [](const Detection2D* a, const Detection2D* b) {
    return std::make_tuple(a->category_id, -a->score, a->bbox[0], a->bbox[1], a->bbox[2], a->bbox[3]) <
           std::make_tuple(b->category_id, -b->score, b->bbox[0], b->bbox[1], b->bbox[2], b->bbox[3]);
  });
  OoidhResult r;
  for (const Detection2D* p : d) {
    const Detection2D& x = *p;
    PoseQuery q;
    q.query_id = static_cast<int>(r.queries.size());
    q.obj_id = x.category_id;
    q.instance = r.count_per_class[x.category_id]++;
    q.score = x.score;
    q.bbox = x.bbox;
    q.u = x.bbox[0] + 0.5 * x.bbox[2];
    q.v = x.bbox[1] + 0.5 * x.bbox[3];
    r.queries.push_back(q);
  }
  return r;
}

}  // namespace dlppf
