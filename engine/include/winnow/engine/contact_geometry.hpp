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
  double width = 0.003;  ///< width = height of the square cross-section, or the circle's diameter [m]
  bool round = false;    ///< a circle of diameter `width` with its crest at top_z, not a square
};

/// Closest point of the bar's cross-section (rectangle, or circle) to (u, z), where u is the across
/// coordinate. Returns the signed distance (negative inside) and writes the outward normal in
/// (nu, nz).
[[nodiscard]] inline double bar_section_distance(const Bar& bar, double u, double z, double& nu, double& nz) {
  const double hw = 0.5 * bar.width;
  const double du = u - bar.centre;
  const double dz = z - (bar.top_z - hw);  // relative to the section's centre (a round bar's axis)
  if (bar.round) {
    const double d = std::sqrt(du * du + dz * dz);
    nu = d > 0.0 ? du / d : 0.0;
    nz = d > 0.0 ? dz / d : 1.0;
    return d - hw;
  }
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

/// The stretch [t_lo, t_hi] ⊂ [0, 1] of the line (u0, z0) + t (du, dz) that lies within R of
/// `bar`'s cross-section, or false when there is none. A round bar's: the chord of the circle of
/// radius width/2 + R. A square bar's (inside the rectangle rounded by R): the line is clipped to
/// the rectangle grown by R, and an end that falls in a corner square of it is moved to where the
/// line meets that corner's circle.
[[nodiscard]] inline bool bar_section_stretch(const Bar& bar, double u0, double z0, double du, double dz, double R,
                                              double& t_lo, double& t_hi) {
  const double hw = 0.5 * bar.width;
  if (bar.round) {
    const double eu = u0 - bar.centre, ez = z0 - (bar.top_z - hw);
    const double a = du * du + dz * dz;
    const double b = eu * du + ez * dz;
    const double c = eu * eu + ez * ez - (hw + R) * (hw + R);
    if (a <= 0.0) {  // the segment runs along the bar: all of it or none
      t_lo = 0.0;
      t_hi = 1.0;
      return c <= 0.0;
    }
    const double disc = b * b - a * c;
    if (disc < 0.0) return false;
    const double root = std::sqrt(disc);
    t_lo = std::max((-b - root) / a, 0.0);
    t_hi = std::min((-b + root) / a, 1.0);
    return t_lo <= t_hi;
  }
  const double lo_u = bar.centre - hw, hi_u = bar.centre + hw;
  const double lo_z = bar.top_z - bar.width, hi_z = bar.top_z;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  auto slab = [&](double p, double d, double a, double b) {
    if (d == 0.0) {
      if (p < a || p > b) {  // parallel to the slab and outside it: empty
        lo = std::numeric_limits<double>::infinity();
        hi = -lo;
      }
      return;
    }
    const double t1 = (a - p) / d, t2 = (b - p) / d;
    lo = std::max(lo, std::min(t1, t2));
    hi = std::min(hi, std::max(t1, t2));
  };
  slab(u0, du, lo_u - R, hi_u + R);
  slab(z0, dz, lo_z - R, hi_z + R);
  if (!(lo <= hi)) return false;
  // An end in a corner square: the rounded rectangle's boundary there is the corner's circle.
  const double a = du * du + dz * dz;
  auto corner_root = [&](double t, bool entry, double& out) {
    if (!std::isfinite(t)) return true;
    const double u = u0 + t * du, z = z0 + t * dz;
    if ((u >= lo_u && u <= hi_u) || (z >= lo_z && z <= hi_z)) return true;  // on a face: exact
    const double cu = u < lo_u ? lo_u : hi_u, cz = z < lo_z ? lo_z : hi_z;
    const double eu = u0 - cu, ez = z0 - cz;
    const double b = eu * du + ez * dz;
    const double disc = b * b - a * (eu * eu + ez * ez - R * R);
    if (disc < 0.0 || a <= 0.0) return false;
    out = (entry ? -b - std::sqrt(disc) : -b + std::sqrt(disc)) / a;
    return true;
  };
  if (!corner_root(lo, true, lo) || !corner_root(hi, false, hi)) return false;
  t_lo = std::max(lo, 0.0);
  t_hi = std::min(hi, 1.0);
  return t_lo <= t_hi;
}

/// Segment (capsule) A against bar B: up to three contacts, `end[0]`, `end[1]` and `crossing`.
/// The bar is infinite along its axis, so the distance is a 2-D problem in the plane across it:
/// the segment's projection against the rectangle. Along the stretch of the axis that is within R
/// of the bar the overlap δ(t) = R − dist(t) is concave (the distance from a convex set along a
/// line is convex), so it is deepest at an end of the segment or inside the stretch, never in
/// two separate places.
///   * end[e]: an end of the segment (t = e) that lies within R of the bar is held there, as on a
///     wall (segment_plane_contact), with its own overlap δ_e: a segment lying along the bar
///     rests on both its ends and resists a torque about its middle; a straw lying along the bar
///     is held at every node (the joint rule of straw.hpp gives an interior node to one segment).
///   * crossing: where the overlap inside the stretch is deeper than at either end (the segment
///     crosses the bar), one contact carries what the ends do not: its overlap δ_c is chosen so
///     that its normal force is the deepest point's less the deeper end's,
///       F(δ_c) = F(δ_max) − F(max(δ_0, δ_1)),  F ∝ δ^p:  δ_c = (δ_max^p − δ_e^p)^{1/p}
///     (p = `force_exponent`: 3/2 for Hertz, 1 for the linear spring), so a segment across the bar
///     is pushed with F(δ_max) whether or not an end lies on it, and the push changes smoothly as
///     an end arrives on the bar or a segment turns from across to along it (from F(δ_max) to
///     F(δ_0) + F(δ_1)). Where the segment's end is an interior joint of a straight straw, the
///     next segment's end contact at that joint and the two crossings add up to the single
///     capsule's F(δ_max): a joint over a bar is pushed once. The normal is the deepest point's;
///     the contact point (and t_a, where the force goes by the lever rule) is the middle of the
///     stretch: a segment lying flat across the bar is pushed in the middle of its top, and as
///     it tilts the point moves smoothly towards the lower edge. (Placing it at the deepest point
///     would make it jump from one edge of the top to the other whenever the tilt changes sign:
///     a segment resting across bars would rock on them, and slide at a lower friction, issue 9.)
/// The candidates for the deepest point are the two segment ends and the points closest to the
/// rectangle's four corners (the closest pair of a segment and a convex polygon always involves
/// one of them); for a round bar, the ends and the point closest to the circle's centre (the
/// distance from a circle along a line is least there).
struct SegmentBarContacts {
  std::optional<ContactGeometry> end[2];   ///< t_a = 0 and t_a = 1
  std::optional<ContactGeometry> crossing;  ///< t_a inside the stretch
};
[[nodiscard]] inline SegmentBarContacts segment_bar_contacts(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                                            double R, const Bar& bar, double force_exponent) {
  SegmentBarContacts out;
  const int across = bar.axis == 0 ? 1 : 0;
  const double hw = 0.5 * bar.width;
  const double u0 = p0[across], z0 = p0[2];
  const double du = p1[across] - u0, dz = p1[2] - z0;
  const double len2 = du * du + dz * dz;
  double best = std::numeric_limits<double>::infinity();
  double t_best = 0.0;
  auto consider = [&](double dist, double t) {
    if (dist < best) {
      best = dist;
      t_best = t;
    }
  };
  double nu = 0.0, nz = 0.0;
  consider(bar_section_distance(bar, u0, z0, nu, nz), 0.0);
  consider(bar_section_distance(bar, u0 + du, z0 + dz, nu, nz), 1.0);
  if (len2 > 0.0 && bar.round) {
    const double t = clamp01(((bar.centre - u0) * du + (bar.top_z - hw - z0) * dz) / len2);
    consider(bar_section_distance(bar, u0 + t * du, z0 + t * dz, nu, nz), t);
  } else if (len2 > 0.0) {
    const double cu[2] = {bar.centre - hw, bar.centre + hw};
    const double cz[2] = {bar.top_z - bar.width, bar.top_z};
    for (double ccu : cu) {
      for (double ccz : cz) {
        const double t = clamp01(((ccu - u0) * du + (ccz - z0) * dz) / len2);
        consider(bar_section_distance(bar, u0 + t * du, z0 + t * dz, nu, nz), t);
      }
    }
  }
  if (best >= R) return out;
  double deepest_end = 0.0;
  for (int e = 0; e < 2; ++e) {
    out.end[e] = ball_bar_contact(e == 0 ? p0 : p1, R, bar);
    if (out.end[e]) {
      out.end[e]->t_a = e;
      deepest_end = std::max(deepest_end, out.end[e]->overlap);
    }
  }
  auto g = ball_bar_contact(p0 + t_best * (p1 - p0), R, bar);
  if (!g) return out;
  // The crossing's share: F(δ_c) = F(δ_max) − F(δ_e). Ends at the deepest overlap (a segment
  // lying along the bar, or resting on it by one end) leave nothing to it.
  const double share = std::pow(g->overlap, force_exponent) - std::pow(deepest_end, force_exponent);
  if (!(share > 0.0)) return out;
  g->overlap = std::pow(share, 1.0 / force_exponent);
  // (A segment exactly along the bar, len2 = 0, has both ends at the deepest overlap: no crossing.)
  double t = t_best;
  double t_lo = 0.0, t_hi = 1.0;
  if (bar_section_stretch(bar, u0, z0, du, dz, R, t_lo, t_hi)) t = 0.5 * (t_lo + t_hi);
  g->t_a = t;
  g->point = p0 + t * (p1 - p0) - (R - 0.5 * g->overlap) * g->normal;
  out.crossing = g;
  return out;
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

/// Segment (capsule) A against a plane wall B, at one end of the axis: `end` 0 (t = 0) or 1
/// (t = 1), when that end's cap reaches the plane. The capsule's distance to a plane is linear
/// along its axis, so its deepest points are the ends; a segment lying flat touches along its
/// length and is held at both ends, each end its own contact with its own overlap R − d_end,
/// d_end the end's distance from the plane (the usual capsule-on-plane pair of contacts). Each
/// contact changes smoothly as the segment tilts; one at the deeper end only would jump from end
/// to end.
[[nodiscard]] inline std::optional<ContactGeometry> segment_plane_contact(const Eigen::Vector3d& p0,
                                                                          const Eigen::Vector3d& p1, double R,
                                                                          const Eigen::Vector3d& plane_point,
                                                                          const Eigen::Vector3d& plane_normal, int end) {
  auto g = sphere_plane_contact(end == 0 ? p0 : p1, R, plane_point, plane_normal);
  if (g) g->t_a = end == 0 ? 0.0 : 1.0;
  return g;
}

}  // namespace winnow::engine
