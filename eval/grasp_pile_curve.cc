// The grasp trials' success rate against the pile's size (eval/grasp_trials.h, RunPileCurve).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "datasets/objects/object_set.h"
#include "eval/grasp_trials.h"
#include "src/core/error.h"
#include "src/core/format.h"
#include "src/core/file_io.h"
#include "src/core/provenance.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

constexpr double kPaperRate = 0.90;  // Le et al., Table 6: 54 of 60 picks

std::string Percent(double rate) { return FormatFixed(100.0 * rate, 1); }

// Where the rate falls through `level` between the measured sizes (linear), -1 above it everywhere, 0
// below it everywhere.
double Crossing(const std::vector<std::pair<int, double>>& curve, double level) {
  if (curve.empty()) return 0.0;
  if (curve.front().second < level) return 0.0;
  for (size_t i = 1; i < curve.size(); ++i) {
    const auto& [n0, r0] = curve[i - 1];
    const auto& [n1, r1] = curve[i];
    if (r1 < level) return n0 + (n1 - n0) * (r0 - level) / (r0 - r1);
  }
  return -1.0;
}

}  // namespace

std::string PileCurveOptions::Check() const {
  if (pile_sizes.empty()) return "pile sizes: give at least one";
  for (size_t i = 0; i < pile_sizes.size(); ++i) {
    if (pile_sizes[i] < 1 || pile_sizes[i] > 12) return "pile sizes must be in 1..12";
    if (i > 0 && pile_sizes[i] <= pile_sizes[i - 1]) return "pile sizes must increase";
  }
  GraspTrialsOptions b = base;
  b.pile_size = pile_sizes.front();
  return b.Check();
}

PileCurveResult RunPileCurve(const PileCurveOptions& o, const std::function<void(int, int, const GraspTrialRecord&)>& progress) {
  if (const std::string e = o.Check(); !e.empty()) ThrowError("", "pile curve options", e);
  MakeDirectories(o.base.out_dir);
  const ObjectSet& set = ObjectSet::Get(o.base.object_set);
  PileCurveResult result;
  const int per_size = static_cast<int>(o.base.objects.size() * o.base.grippers.size()) * o.base.trials;
  const int total = per_size * static_cast<int>(o.pile_sizes.size());
  for (size_t k = 0; k < o.pile_sizes.size(); ++k) {
    GraspTrialsOptions t = o.base;
    t.pile_size = o.pile_sizes[k];
    t.out_dir = (fs::path(o.base.out_dir) / ("pile_" + std::to_string(t.pile_size))).string();
    const int done_before = per_size * static_cast<int>(k);
    const GraspTrialsSummary s = RunGraspTrials(t, [&](int done, int, const GraspTrialRecord& r) {
      if (progress) progress(done_before + done, total, r);
    });
    for (const std::string& f : s.files) result.files.push_back("pile_" + std::to_string(t.pile_size) + "/" + f);
    for (GripperKind g : o.base.grippers) {
      PileCurvePoint p;
      p.pile_size = t.pile_size;
      p.gripper = g;
      for (int obj : o.base.objects) {
        const int n = s.total.at({g, obj}), ok = s.success.at({g, obj});
        p.objects[obj] = {n, ok};
        p.total += n;
        p.success += ok;
      }
      result.points.push_back(p);
    }
  }
  // The tables: one row per size, a column per gripper and object.
  std::string md = "# Grasp success against the pile's size\n\nMade by `" +
                   (o.base.command.empty() ? std::string("dlppf grasp --pile-curve") : o.base.command) + "` · git " +
                   GitRevision() + " · seed " + std::to_string(o.base.seed) + "\n\n" + std::to_string(o.base.trials) +
                   " trials per object and pile size; each size's piles as `dlppf grasp --pile N` drops them (the target's "
                   "class first, then the other objects in turn) into " + (o.base.bin ? "a bin" : "the turntable") +
                   "; the trials of each size in pile_<N>/. The paper's Table 6 averages 90 % (54 of 60) on piles of its "
                   "own density.\n\n| pile size |";
  std::string csv = "pile_size,gripper,object,trials,success,rate\n";
  std::string sep = "|---:|";
  for (GripperKind g : o.base.grippers) {
    const std::string label = g == GripperKind::k2F85 ? "2F-85" : "suction";
    for (int obj : o.base.objects) {
      md += " " + set.Lookup(obj).display_name + ", " + label + " (%) |";
      sep += "---:|";
    }
    md += " average, " + label + " (%, +- 1 s.e.) |";
    sep += "---:|";
  }
  md += "\n" + sep + "\n";
  std::map<GripperKind, std::vector<std::pair<int, double>>> curves;
  for (int n : o.pile_sizes) {
    md += "| " + std::to_string(n) + " |";
    for (GripperKind g : o.base.grippers) {
      const auto it = std::find_if(result.points.begin(), result.points.end(),
                                   [&](const PileCurvePoint& p) { return p.pile_size == n && p.gripper == g; });
      for (int obj : o.base.objects) {
        const auto [trials, ok] = it->objects.at(obj);
        md += " " + Percent(double(ok) / trials) + " (" + std::to_string(ok) + "/" + std::to_string(trials) + ") |";
        csv += std::to_string(n) + "," + GripperKindName(g) + "," + set.Lookup(obj).name + "," + std::to_string(trials) + "," +
               std::to_string(ok) + "," + Percent(double(ok) / trials) + "\n";
      }
      const double rate = double(it->success) / it->total;
      // The binomial standard error of the rate over this size's trials.
      md += " " + Percent(rate) + " +- " + Percent(std::sqrt(rate * (1.0 - rate) / it->total)) + " |";
      curves[g].emplace_back(n, rate);
    }
    md += "\n";
  }
  md += "\n";
  for (GripperKind g : o.base.grippers) {
    const double c = Crossing(curves[g], kPaperRate);
    result.crossing[g] = c;
    std::string above;
    for (const auto& [n, rate] : curves[g])
      if (rate >= kPaperRate - 1e-12) above += (above.empty() ? "" : ", ") + std::to_string(n);
    const std::string label = g == GripperKind::k2F85 ? "2F-85" : "suction cup";
    md += "- " + label + ": at or above the paper's 90 % at pile sizes " + (above.empty() ? std::string("none") : above) + "; ";
    if (c < 0)
      md += "never below it up to " + std::to_string(o.pile_sizes.back()) + ".\n";
    else if (c == 0)
      md += "below it already at " + std::to_string(o.pile_sizes.front()) + ".\n";
    else
      md += "it first falls below it at a pile of " + FormatFixed(c, 1) + " objects (linear between the measured sizes).\n";
  }
  WriteFileAtomic((fs::path(o.base.out_dir) / "pile_curve.md").string(), md);
  WriteFileAtomic((fs::path(o.base.out_dir) / "pile_curve.csv").string(), csv);
  result.files.insert(result.files.begin(), {"pile_curve.md", "pile_curve.csv"});
  return result;
}

}  // namespace dlppf
