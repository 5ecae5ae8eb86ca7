// SPDX-License-Identifier: MIT
#pragma once
// Contact geometry, one function per pair of shapes (STYLE §4). Each returns the overlap of the
// two surfaces, or std::nullopt when they do not touch. The force law (contact_law.hpp) does not
// care which shapes met: it only sees a ContactGeometry.
//
// Shapes:
//   sphere   centre x, radius r
//   segment  capsule of radius R around the axis p0 → p1 (a straw segment, rounded ends);
//            points on the axis are p(t) = p0 + t (p1 − p0), t ∈ [0, 1]
//   bar      a grating bar: an infinitely long prism of square cross-section, axis-aligned,
//            running along x (axis = 0) or y (axis = 1), |across − centre| ≤ width/2, −width ≤ z − top ≤ 0
//   plane    a wall: point on it and unit normal pointing into the box
//
// Conventions: `normal` is a unit vector pointing from body B towards body A (the first argument);
// `overlap` δ > 0 is the interpenetration depth; `point` is the middle of the overlap region
// (where forces act); `t_a`, `t_b` are the axis parameters of the contact on segments (0 for
// spheres, bars and planes).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace winnow::engine {

struct ContactGeometry {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, from B towards A
  double overlap = 0.0;                                ///< δ [m], > 0 in contact
  Eigen::Vector3d point = Eigen::Vector3d::Zero();     ///< contact point [m]
  double t_a = 0.0;                                    ///< axis parameter on A (segments)
  double t_b = 0.0;                                    ///< axis parameter on B (segments)
};

/// Closest-point parameters (s on segment p, t on segment q) between two segments; for (nearly)
/// parallel segments the middle of the overlapping stretch is taken, so that two straws lying
/// side by side touch in the middle rather than at one end (no spurious torque).
struct SegmentClosestPoints {
  double s = 0.0;
  double t = 0.0;
};

[[nodiscard]] inline double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

/// Parameter of the point on segment p0 + t·d closest to point x.
[[nodiscard]] inline double closest_parameter_on_segment(const Eigen::Vector3d& x, const Eigen::Vector3d& p0,
                                                         const Eigen::Vector3d& d) {
  const double dd = d.squaredNorm();
  if (dd <= 0.0) return 0.0;
  return clamp01((x - p0).dot(d) / dd);
}

[[nodiscard]] inline SegmentClosestPoints segment_closest_points(const Eigen::Vector3d& p0, const Eigen::Vector3d& d1,
                                                                 const Eigen::Vector3d& q0, const Eigen::Vector3d& d2) {
  // Ericson, Real-Time Collision Detection (2005) §5.1.9, with a middle-of-overlap rule for
  // parallel segments.
  const Eigen::Vector3d r = p0 - q0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  if (a <= 0.0 && e <= 0.0) return {0.0, 0.0};
  if (a <= 0.0) return {0.0, clamp01(f / e)};
  const double c = d1.dot(r);
  if (e <= 0.0) return {clamp01(-c / a), 0.0};
  const double b = d1.dot(d2);
  const double denom = a * e - b * b;
  double s = 0.0;
  if (denom <= 1e-10 * a * e) {
    // Parallel: project q's ends onto p's axis, take the middle of the overlap of [0, 1].
    const double u0 = -c / a;             // q0 on p's axis
    const double u1 = (-c + b) / a;       // q0 + d2 on p's axis
    const double lo = std::max(0.0, std::min(u0, u1));
    const double hi = std::min(1.0, std::max(u0, u1));
    if (lo <= hi) {
      s = 0.5 * (lo + hi);
    } else {
      s = std::max(u0, u1) < 0.0 ? 0.0 : 1.0;
    }
    const double t = clamp01((b * s + f) / e);
    return {clamp01((b * t - c) / a), t};
  }
  s = clamp01((b * f - c * e) / denom);
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = clamp01(-c / a);
  } else if (t > 1.0) {
    t = 1.0;
    s = clamp01((b - c) / a);
  }
  return {s, t};
}

/// Sphere A against sphere B.
[[nodiscard]] inline std::optional<ContactGeometry> sphere_sphere_contact(const Eigen::Vector3d& xa, double ra,
                                                                          const Eigen::Vector3d& xb, double rb) {
  const Eigen::Vector3d d = xa - xb;
  const double dist2 = d.squaredNorm();
  const double sum = ra + rb;
  if (dist2 >= sum * sum || dist2 <= 0.0) return std::nullopt;
  const double dist = std::sqrt(dist2);
  ContactGeometry g;
  g.normal = d / dist;
  g.overlap = sum - dist;
  g.point = xa - (ra - 0.5 * g.overlap) * g.normal;
  return g;
}

/// Sphere A against segment (capsule) B.
[[nodiscard]] inline std::optional<ContactGeometry> sphere_segment_contact(const Eigen::Vector3d& x, double r,
                                                                           const Eigen::Vector3d& p0,
                                                                           const Eigen::Vector3d& p1, double R) {
  const Eigen::Vector3d d = p1 - p0;
  const double t = closest_parameter_on_segment(x, p0, d);
  auto g = sphere_sphere_contact(x, r, p0 + t * d, R);
  if (g) g->t_b = t;
  return g;
}

/// Segment A against segment B (both capsules).
[[nodiscard]] inline std::optional<ContactGeometry> segment_segment_contact(const Eigen::Vector3d& p0,
                                                                            const Eigen::Vector3d& p1, double Ra,
                                                                            const Eigen::Vector3d& q0,
                                                                            const Eigen::Vector3d& q1, double Rb) {
  const Eigen::Vector3d d1 = p1 - p0;
  const Eigen::Vector3d d2 = q1 - q0;
  const SegmentClosestPoints cp = segment_closest_points(p0, d1, q0, d2);
  auto g = sphere_sphere_contact(p0 + cp.s * d1, Ra, q0 + cp.t * d2, Rb);
  if (g) {
    g->t_a = cp.s;
    g->t_b = cp.t;
  }
  return g;
}

/// One grating bar (see the header comment). `axis` is the direction the bar runs in.
struct Bar {
  int axis = 0;          ///< 0: runs along x (so it sits at y = centre); 1: runs along y (x = centre)
  double centre = 0.0;   ///< coordinate across the bar of its centre line [m]
  double top_z = 0.0;    ///< z of its top face [m]
  double width = 0.003;  ///< width = height of the square cross-section [m]
};

/// Closest point of the bar's cross-section rectangle to (u, z), where u is the across coordinate.
/// Returns the signed distance (negative inside) and writes the outward normal in (nu, nz).
[[nodiscard]] inline double bar_section_distance(const Bar& bar, double u, double z, double& nu, double& nz) {
  const double hw = 0.5 * bar.width;
  const double du = u - bar.centre;
  const double dz = z - (bar.top_z - hw);  // relative to the section's centre
  const double qu = std::abs(du) - hw;
  const double qz = std::abs(dz) - hw;
  if (qu > 0.0 || qz > 0.0) {
    const double eu = std::max(qu, 0.0);
    const double ez = std::max(qz, 0.0);
    const double dist = std::sqrt(eu * eu + ez * ez);
    nu = std::copysign(eu, du) / dist;
    nz = std::copysign(ez, dz) / dist;
    return dist;
  }
  // Inside: leave through the nearest face.
  if (qu > qz) {
    nu = std::copysign(1.0, du);
    nz = 0.0;
    return qu;
  }
  nu = 0.0;
  nz = std::copysign(1.0, dz);
  return qz;
}

/// A ball of radius r centred at x against bar B (a sphere, or a capsule's closest axis point).
[[nodiscard]] inline std::optional<ContactGeometry> ball_bar_contact(const Eigen::Vector3d& x, double r, const Bar& bar) {
  const int across = bar.axis == 0 ? 1 : 0;
  double nu = 0.0;
  double nz = 0.0;
  const double dist = bar_section_distance(bar, x[across], x[2], nu, nz);
  if (dist >= r) return std::nullopt;
  ContactGeometry g;
  g.normal.setZero();
  g.normal[across] = nu;
  g.normal[2] = nz;
  g.overlap = r - dist;
  g.point = x - (r - 0.5 * g.overlap) * g.normal;
  return g;
}

/// Sphere A against bar B.
[[nodiscard]] inline std::optional<ContactGeometry> sphere_bar_contact(const Eigen::Vector3d& x, double r,
                                                                       const Bar& bar) {
  return ball_bar_contact(x, r, bar);
}

/// Segment (capsule) A against bar B. The bar is infinite along its axis, so the distance is a
/// 2-D problem in the plane across it: the segment's projection against the rectangle. The
/// candidates are the two segment ends and the rectangle's four corners (the closest pair of a
/// segment and a convex polygon always involves one of them); equal candidates (a segment lying
/// flat across the bar) are averaged, so the contact sits in the middle of the bar's top.
[[nodiscard]] inline std::optional<ContactGeometry> segment_bar_contact(const Eigen::Vector3d& p0,
                                                                        const Eigen::Vector3d& p1, double R,
                                                                        const Bar& bar) {
  const int across = bar.axis == 0 ? 1 : 0;
  const double hw = 0.5 * bar.width;
  const double u0 = p0[across], z0 = p0[2];
  const double du = p1[across] - u0, dz = p1[2] - z0;
  const double len2 = du * du + dz * dz;
  double best = std::numeric_limits<double>::infinity();
  double t_sum = 0.0;
  int n_best = 0;
  auto consider = [&](double dist, double t) {
    const double tol = 1e-9 * bar.width;
    if (dist < best - tol) {
      best = dist;
      t_sum = t;
      n_best = 1;
    } else if (dist <= best + tol) {
      t_sum += t;
      ++n_best;
    }
  };
  double nu = 0.0, nz = 0.0;
  consider(bar_section_distance(bar, u0, z0, nu, nz), 0.0);
  consider(bar_section_distance(bar, u0 + du, z0 + dz, nu, nz), 1.0);
  if (len2 > 0.0) {
    const double cu[2] = {bar.centre - hw, bar.centre + hw};
    const double cz[2] = {bar.top_z - bar.width, bar.top_z};
    for (double ccu : cu) {
      for (double ccz : cz) {
        const double t = clamp01(((ccu - u0) * du + (ccz - z0) * dz) / len2);
        consider(bar_section_distance(bar, u0 + t * du, z0 + t * dz, nu, nz), t);
      }
    }
  }
  if (best >= R) return std::nullopt;
  const double t = t_sum / n_best;
  auto g = ball_bar_contact(p0 + t * (p1 - p0), R, bar);
  if (g) g->t_a = t;
  return g;
}

/// Sphere A against a plane wall B (unit normal pointing into the box).
[[nodiscard]] inline std::optional<ContactGeometry> sphere_plane_contact(const Eigen::Vector3d& x, double r,
                                                                         const Eigen::Vector3d& plane_point,
                                                                         const Eigen::Vector3d& plane_normal) {
  const double dist = (x - plane_point).dot(plane_normal);
  if (dist >= r) return std::nullopt;
  ContactGeometry g;
  g.normal = plane_normal;
  g.overlap = r - dist;
  g.point = x - (r - 0.5 * g.overlap) * plane_normal;
  return g;
}

/// Segment (capsule) A against a plane wall B: the deeper end, or the middle when both ends are
/// equally deep (a straw lying flat on the wall).
[[nodiscard]] inline std::optional<ContactGeometry> segment_plane_contact(const Eigen::Vector3d& p0,
                                                                          const Eigen::Vector3d& p1, double R,
                                                                          const Eigen::Vector3d& plane_point,
                                                                          const Eigen::Vector3d& plane_normal) {
  const double d0 = (p0 - plane_point).dot(plane_normal);
  const double d1 = (p1 - plane_point).dot(plane_normal);
  const double tol = 1e-9 * R;
  double t = 0.0;
  if (std::abs(d0 - d1) <= tol) {
    t = 0.5;
  } else if (d1 < d0) {
    t = 1.0;
  }
  const double dist = std::min(d0, d1);
  if (dist >= R) return std::nullopt;
  ContactGeometry g;
  g.normal = plane_normal;
  g.overlap = R - dist;
  g.point = p0 + t * (p1 - p0) - (R - 0.5 * g.overlap) * plane_normal;
  g.t_a = t;
  return g;
}

}  // namespace winnow::engine
