#include "datasets/objects/sdf.h"

#include <algorithm>
#include <cmath>

namespace dlppf {
namespace sdf {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// A primitive: distance function plus one colour.
template <typename F>
class Prim : public Node {
 public:
  Prim(F f, const Color& c) : f_(std::move(f)), color_(c) {}
  Sample Eval(const Vector3d& p) const override { return {f_(p), color_}; }

 private:
  F f_;
  Color color_;
};

template <typename F>
NodePtr MakePrim(F f, const Color& c) {
  return std::make_shared<Prim<F>>(std::move(f), c);
}

// Polynomial smooth minimum (Quilez): returns the blended value and the mix factor of b.
std::pair<double, double> SmoothMin(double a, double b, double k) {
  if (k <= 0.0) return a < b ? std::make_pair(a, 0.0) : std::make_pair(b, 1.0);
  const double h = std::clamp(0.5 + 0.5 * (a - b) / k, 0.0, 1.0);
  return {b * h + a * (1.0 - h) - k * h * (1.0 - h), h};
}

class UnionNode : public Node {
 public:
  UnionNode(std::vector<NodePtr> parts, double k) : parts_(std::move(parts)), k_(k) {}
  Sample Eval(const Vector3d& p) const override {
    Sample s = parts_[0]->Eval(p);
    for (size_t i = 1; i < parts_.size(); ++i) {
      const Sample t = parts_[i]->Eval(p);
      const auto [d, h] = SmoothMin(s.d, t.d, k_);
      s.color = (1.0 - h) * s.color + h * t.color;
      s.d = d;
    }
    return s;
  }

 private:
  std::vector<NodePtr> parts_;
  double k_;
};

class SubtractNode : public Node {
 public:
  SubtractNode(NodePtr a, NodePtr b, double k) : a_(std::move(a)), b_(std::move(b)), k_(k) {}
  Sample Eval(const Vector3d& p) const override {
    Sample s = a_->Eval(p);
    const Sample t = b_->Eval(p);
    s.d = -SmoothMin(-s.d, t.d, k_).first;  // smooth max(a, -b)
    return s;
  }

 private:
  NodePtr a_, b_;
  double k_;
};

class IntersectNode : public Node {
 public:
  IntersectNode(NodePtr a, NodePtr b, double k) : a_(std::move(a)), b_(std::move(b)), k_(k) {}
  Sample Eval(const Vector3d& p) const override {
    Sample s = a_->Eval(p);
    const Sample t = b_->Eval(p);
    s.d = -SmoothMin(-s.d, -t.d, k_).first;  // smooth max(a, b)
    return s;
  }

 private:
  NodePtr a_, b_;
  double k_;
};

class TransformNode : public Node {
 public:
  TransformNode(const Pose& T_obj_child, NodePtr child) : T_child_obj_(T_obj_child.inverse()), child_(std::move(child)) {}
  Sample Eval(const Vector3d& p) const override { return child_->Eval(T_child_obj_ * p); }

 private:
  Pose T_child_obj_;
  NodePtr child_;
};

class PaintNode : public Node {
 public:
  PaintNode(NodePtr base, NodePtr mask, const Color& c) : base_(std::move(base)), mask_(std::move(mask)), color_(c) {}
  Sample Eval(const Vector3d& p) const override {
    Sample s = base_->Eval(p);
    if (mask_->Eval(p).d < 0.0) s.color = color_;
    return s;
  }

 private:
  NodePtr base_, mask_;
  Color color_;
};

// Exact signed distance to a closed 2D polygon (Quilez, "sdPolygon", winding-number sign).
double PolygonSdf(const std::vector<Vector2d>& v, const Vector2d& p) {
  double d = (p - v[0]).squaredNorm();
  double s = 1.0;
  for (size_t i = 0, j = v.size() - 1; i < v.size(); j = i, ++i) {
    const Vector2d e = v[j] - v[i];
    const Vector2d w = p - v[i];
    const Vector2d b = w - e * std::clamp(w.dot(e) / e.dot(e), 0.0, 1.0);
    d = std::min(d, b.squaredNorm());
    const bool c1 = p.y() >= v[i].y(), c2 = p.y() < v[j].y(), c3 = e.x() * w.y() > e.y() * w.x();
    if ((c1 && c2 && c3) || (!c1 && !c2 && !c3)) s = -s;
  }
  return s * std::sqrt(d);
}

// Polygon shrunk by r along its vertex bisectors (so that rounding by r restores the outline for
// convex corners).
std::vector<Vector2d> Inset(const std::vector<Vector2d>& v, double r) {
  std::vector<Vector2d> out(v.size());
  const size_t n = v.size();
  for (size_t i = 0; i < n; ++i) {
    const Vector2d a = (v[i] - v[(i + n - 1) % n]).normalized();
    const Vector2d b = (v[(i + 1) % n] - v[i]).normalized();
    const Vector2d na(-a.y(), a.x()), nb(-b.y(), b.x());  // inward normals of a CCW polygon
    Vector2d bis = na + nb;
    const double c = bis.norm();
    bis = c > 1e-9 ? Vector2d(bis / c) : na;
    const double cos_half = std::max(0.2, bis.dot(na));
    out[i] = v[i] + bis * (r / cos_half);
  }
  return out;
}

}  // namespace

Color Rgb(int r, int g, int b) { return Color(r, g, b) / 255.0; }

NodePtr Sphere(const Vector3d& c, double r, const Color& color) {
  return MakePrim([c, r](const Vector3d& p) { return (p - c).norm() - r; }, color);
}

NodePtr Ellipsoid(const Vector3d& c, const Vector3d& radii, const Color& color) {
  return MakePrim(
      [c, radii](const Vector3d& p) {
        const Vector3d q = p - c;
        const double k0 = q.cwiseQuotient(radii).norm();
        const double k1 = q.cwiseQuotient(radii.cwiseProduct(radii)).norm();
        return k1 > 0 ? k0 * (k0 - 1.0) / k1 : -radii.minCoeff();
      },
      color);
}

NodePtr RoundBox(const Vector3d& c, const Vector3d& half, double rounding, const Color& color) {
  const Vector3d b = half - Vector3d::Constant(rounding);
  return MakePrim(
      [c, b, rounding](const Vector3d& p) {
        const Vector3d q = (p - c).cwiseAbs() - b;
        return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - rounding;
      },
      color);
}

NodePtr Capsule(const Vector3d& a, const Vector3d& b, double r, const Color& color) {
  return RoundCone(a, b, r, r, color);
}

NodePtr RoundCone(const Vector3d& a, const Vector3d& b, double r1, double r2, const Color& color) {
  // Quilez's exact sdRoundCone between two points.
  return MakePrim(
      [a, b, r1, r2](const Vector3d& p) {
        const Vector3d ba = b - a;
        const double l2 = ba.squaredNorm();
        const double rr = r1 - r2;
        const double a2 = l2 - rr * rr;
        const double il2 = 1.0 / l2;
        const Vector3d pa = p - a;
        const double y = pa.dot(ba);
        const double z = y - l2;
        const double x2 = (pa * l2 - ba * y).squaredNorm();
        const double y2 = y * y * l2;
        const double z2 = z * z * l2;
        const double k = (rr >= 0 ? 1.0 : -1.0) * rr * rr * x2;
        if ((z >= 0 ? 1.0 : -1.0) * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - r2;
        if ((y >= 0 ? 1.0 : -1.0) * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - r1;
        return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - r1;
      },
      color);
}

NodePtr Cylinder(const Vector3d& a, const Vector3d& b, double r, double rounding, const Color& color) {
  const Vector3d axis = (b - a).normalized();
  const double half = 0.5 * (b - a).norm();
  const Vector3d c = 0.5 * (a + b);
  return MakePrim(
      [axis, half, c, r, rounding](const Vector3d& p) {
        const Vector3d q = p - c;
        const double h = q.dot(axis);
        const double radial = (q - h * axis).norm();
        const Vector2d d(radial - (r - rounding), std::abs(h) - (half - rounding));
        return std::min(std::max(d.x(), d.y()), 0.0) + d.cwiseMax(0.0).norm() - rounding;
      },
      color);
}

NodePtr Torus(const Vector3d& c, const Vector3d& axis_in, double R, double r, const Color& color) {
  const Vector3d axis = axis_in.normalized();
  return MakePrim(
      [c, axis, R, r](const Vector3d& p) {
        const Vector3d q = p - c;
        const double h = q.dot(axis);
        const double radial = (q - h * axis).norm();
        return Vector2d(radial - R, h).norm() - r;
      },
      color);
}

NodePtr Extrusion(const std::vector<Vector2d>& polygon, const Vector3d& origin, const Vector3d& u_axis,
                  const Vector3d& v_axis, double half_depth, double rounding, const Color& color) {
  const Vector3d u = u_axis.normalized(), v = v_axis.normalized(), w = u.cross(v).normalized();
  const std::vector<Vector2d> inner = Inset(polygon, rounding);
  return MakePrim(
      [inner, origin, u, v, w, half_depth, rounding](const Vector3d& p) {
        const Vector3d q = p - origin;
        const double d2 = PolygonSdf(inner, Vector2d(q.dot(u), q.dot(v)));
        const Vector2d d(d2, std::abs(q.dot(w)) - (half_depth - rounding));
        return std::min(std::max(d.x(), d.y()), 0.0) + d.cwiseMax(0.0).norm() - rounding;
      },
      color);
}

NodePtr HalfSpace(const Vector3d& n_in, double offset) {
  const Vector3d n = n_in.normalized();
  return MakePrim([n, offset](const Vector3d& p) { return p.dot(n) - offset; }, Color::Ones());
}

NodePtr Union(const std::vector<NodePtr>& parts, double k) { return std::make_shared<UnionNode>(parts, k); }
NodePtr Subtract(const NodePtr& a, const NodePtr& b, double k) { return std::make_shared<SubtractNode>(a, b, k); }
NodePtr Intersect(const NodePtr& a, const NodePtr& b, double k) { return std::make_shared<IntersectNode>(a, b, k); }
NodePtr Transformed(const Pose& T, const NodePtr& child) { return std::make_shared<TransformNode>(T, child); }
NodePtr Paint(const NodePtr& base, const NodePtr& mask, const Color& c) {
  return std::make_shared<PaintNode>(base, mask, c);
}

Vector3d Normal(const Node& node, const Vector3d& p, double h) {
  Vector3d g;
  for (int k = 0; k < 3; ++k) {
    Vector3d e = Vector3d::Zero();
    e[k] = h;
    g[k] = node.Eval(p + e).d - node.Eval(p - e).d;
  }
  const double n = g.norm();
  return n > 0 ? Vector3d(g / n) : Vector3d::UnitZ();
}

}  // namespace sdf
}  // namespace dlppf
