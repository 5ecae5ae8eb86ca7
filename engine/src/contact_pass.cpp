// SPDX-License-Identifier: MIT
#include "contact_pass.hpp"

#include "obstacles.hpp"
#include "winnow/engine/contact_geometry.hpp"
#include "winnow/engine/contact_law.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace winnow::engine {

namespace {

// ---------------------------------------------------------------- one kernel per pair type

/// A sphere–sphere contact: geometry, lever arms a_i, a_j to the contact point, m*, R*, a_j/a_i.
struct SpherePair {
  ContactGeometry geo;
  double ai, aj, m_eff, r_eff, lever_ratio;
};
/// d = x_i − x_j (minimum image). False when the spheres do not touch.
[[gnu::always_inline]] inline bool sphere_pair(const Vec3& d, double ri, double rj, double mi, double mj, SpherePair& c) {
  const double sum = ri + rj;
  const double dist2 = d.squaredNorm();
  if (dist2 >= sum * sum) return false;
  const double dist = std::sqrt(dist2);
  c.geo.normal = d * (1.0 / dist);
  c.geo.overlap = sum - dist;
  c.ai = ri - 0.5 * c.geo.overlap;
  c.aj = rj - 0.5 * c.geo.overlap;
  // m*, R* and a_j/a_i from one division.
  const double msum = mi + mj;
  const double inv = 1.0 / (msum * sum * c.ai);
  c.m_eff = mi * mj * sum * c.ai * inv;
  c.r_eff = ri * rj * msum * c.ai * inv;
  c.lever_ratio = c.aj * msum * sum * inv;
  return true;
}

// The joint rule (straw.hpp, "one contact per joint region"; Yade's
// Ig2_Sphere_GridConnection_ScGridCoGeom decides alike). A contact clamped to a segment's far
// end (t = 1) at an interior joint belongs to the next segment (StrawStore::owns_contact). One
// clamped to its start (t = 0) at an interior joint belongs to the previous segment when the
// other body projects onto that one before its end (parameter < 1 there: it holds the body
// inside itself); when the body projects past the joint on both (the convex side of a bent
// joint) the segment that starts there keeps it. On the concave side, where the body projects
// inside both segments, both touch it and both hold their contact. So a body near the joint of
// a straight straw feels the one capsule that the chain's union is, and as it crosses the joint
// the contact passes from one segment to the next at the same point with the same overlap.
// Each decision uses the neighbour's parameter computed from the same expressions (the same
// image, the same closest-point function) as the neighbour's own pair, so the two pairs agree
// to the bit on who holds the contact.

using SphereSegmentPair = StrawContact;  ///< geo.t_b: the segment's axis parameter
using SegmentPair = StrawContact;        ///< geo.t_a, geo.t_b: the two axis parameters

/// The image of segment `seg` nearest to x (periodic boundary): its two end points.
struct SegmentImage {
  Vec3 p0, p1;
};
[[gnu::always_inline]] inline SegmentImage segment_image_near(const SimulationState& s, const Vec3& x,
                                                              std::uint32_t seg) {
  const StrawStore& st = s.straws;
  const std::uint32_t a = st.seg_node[seg];
  const Vec3 shift = s.period.image_shift(x - st.segment_midpoint(seg));
  return {st.x[a] - shift, st.x[a + 1] - shift};
}

/// Sphere i against segment `seg`: geometry, m* at the contact point, R*, and who holds it.
[[gnu::always_inline]] inline JointHold sphere_segment_pair(const SimulationState& s, std::size_t i, std::uint32_t seg,
                                                            SphereSegmentPair& c) {
  const StrawStore& st = s.straws;
  const Vec3& xi = s.spheres.x[i];
  const SegmentImage im = segment_image_near(s, xi, seg);
  const double R = st.segment_radius_m(seg);
  const double ri = s.spheres.radius_m[i];
  auto geo = sphere_segment_contact(xi, ri, im.p0, im.p1, R);
  if (!geo) return c.hold = JointHold::apart;
  c.geo = *geo;
  const double t = geo->t_b;
  c.hold = JointHold::here;
  if (!st.owns_contact(seg, t)) {
    c.hold = JointHold::neighbour;
  } else if (t <= 0.0 && st.starts_at_joint(seg)) {
    const SegmentImage prev = segment_image_near(s, xi, seg - 1);
    if (closest_parameter_on_segment(xi, prev.p0, prev.p1 - prev.p0) < 1.0) c.hold = JointHold::neighbour;
  }
  const double mi = s.spheres.mass_kg[i];
  const double m_seg = st.segment_point_mass(seg, t);
  c.m_eff = mi * m_seg / (mi + m_seg);
  c.r_eff = ri * R / (ri + R);
  return c.hold;
}

/// The closest-point parameters of segments sa and sb (sb's image nearest to sa), as
/// segment_segment_contact computes them; p0..q1 are the end points it used.
struct SegmentPairImage {
  Vec3 p0, p1, q0, q1;
};
[[gnu::always_inline]] inline SegmentPairImage segment_pair_image(const SimulationState& s, std::uint32_t sa,
                                                                  std::uint32_t sb) {
  const StrawStore& st = s.straws;
  const std::uint32_t a = st.seg_node[sa], b = st.seg_node[sb];
  const Vec3 shift = s.period.image_shift(st.segment_midpoint(sa) - st.segment_midpoint(sb));
  return {st.x[a], st.x[a + 1], st.x[b] - shift, st.x[b + 1] - shift};
}
[[gnu::always_inline]] inline SegmentClosestPoints segment_pair_parameters(const SimulationState& s, std::uint32_t sa,
                                                                           std::uint32_t sb) {
  const SegmentPairImage im = segment_pair_image(s, sa, sb);
  return segment_closest_points(im.p0, im.p1 - im.p0, im.q0, im.q1 - im.q0);
}

/// The joint rule on one side of a segment–segment pair: does segment `g` (at parameter t) hold
/// its contact with segment `other`, or the neighbouring segment of g at that joint? A
/// neighbour that may not touch `other` (adjacent to it in one straw) leaves it to g.
/// `g_first`: g is the pair's first segment (the neighbour pair keeps that order, see below).
[[gnu::always_inline]] inline bool segment_side_holds(const SimulationState& s, std::uint32_t g, double t,
                                                      std::uint32_t other, bool g_first) {
  const StrawStore& st = s.straws;
  if (!st.owns_contact(g, t)) return st.adjacent(g + 1, other);
  if (!(t <= 0.0 && st.starts_at_joint(g)) || st.adjacent(g - 1, other)) return true;
  // The neighbour pair (g − 1, other) keeps the list's order: g < other implies g − 1 < other,
  // and other < g implies other < g − 1 (a straw's segments are contiguous and adjacent
  // segments are no pair).
  const SegmentClosestPoints cp = g_first ? segment_pair_parameters(s, g - 1, other) : segment_pair_parameters(s, other, g - 1);
  return (g_first ? cp.s : cp.t) >= 1.0;
}

/// Segments sa < sb: geometry, m* at the two contact points, R*, and who holds the contact.
[[gnu::always_inline]] inline JointHold segment_pair(const SimulationState& s, std::uint32_t sa, std::uint32_t sb,
                                                     SegmentPair& c) {
  const StrawStore& st = s.straws;
  const SegmentPairImage im = segment_pair_image(s, sa, sb);
  const double Ra = st.segment_radius_m(sa);
  const double Rb = st.segment_radius_m(sb);
  auto geo = segment_segment_contact(im.p0, im.p1, Ra, im.q0, im.q1, Rb);
  if (!geo) return c.hold = JointHold::apart;
  c.geo = *geo;
  const bool held = segment_side_holds(s, sa, geo->t_a, sb, true) && segment_side_holds(s, sb, geo->t_b, sa, false);
  c.hold = held ? JointHold::here : JointHold::neighbour;
  const double m1 = st.segment_point_mass(sa, geo->t_a);
  const double m2 = st.segment_point_mass(sb, geo->t_b);
  c.m_eff = m1 * m2 / (m1 + m2);
  c.r_eff = Ra * Rb / (Ra + Rb);
  return c.hold;
}

// A contact that crosses a joint passes from one pair to its neighbour at the same point with the
// same overlap; its tangential (and rolling) history goes with it, so friction does not start
// again from zero. The pair that has just taken a contact (holds it now, did not hold one before)
// takes the history of a neighbouring pair that held one in the last step and now touches but
// leaves the contact to it. The law turns the carried spring into the new tangent plane at its
// first use, keeping its length (contact_law.hpp, tangential_force), as for any turning contact.

/// Within one sphere's row of sphere–segment pairs [begin, end) (sorted by segment, so the
/// neighbours of a straw's segment sit beside it), `found` their contacts this step.
void hand_over_sphere_row(PairLists& pl, const StrawStore& st, std::uint32_t begin, std::uint32_t end,
                          const StrawContact* found, bool rolling) {
  for (std::uint32_t p = begin; p < end; ++p) {
    if (found[p - begin].hold != JointHold::here || pl.sg_active[p]) continue;
    const std::uint32_t seg = pl.sg_seg[p];
    for (const std::uint32_t q : {p - 1, p + 1}) {
      if (q < begin || q >= end || !pl.sg_active[q] || found[q - begin].hold != JointHold::neighbour) continue;
      const std::uint32_t other = pl.sg_seg[q];
      if (st.seg_straw[other] != st.seg_straw[seg] || !st.adjacent(other, seg)) continue;
      pl.sg_shear[p] = pl.sg_shear[q];
      if (rolling) pl.sg_rolling[p] = pl.sg_rolling[q];
      break;
    }
  }
}

/// Segment–segment pair p (`pl.gg_contact` the pairs' contacts this step): the neighbours of
/// (a, b) at a joint are (a ± 1, b) and (a, b ± 1), all in the list's order
/// (segment_side_holds), so the carried history needs no change of sign. Only a pair that holds
/// its contact is written and only one that leaves it to a neighbour is read, so the pairs can
/// be handed over in parallel, in any order, with the same result.
void hand_over_segment_pair(PairLists& pl, const StrawStore& st, std::size_t p) {
  if (pl.gg_contact[p].hold != JointHold::here || pl.gg_active[p]) return;
  const auto ns = static_cast<std::int64_t>(st.segment_count());
  const std::int64_t a = pl.gg_a[p], b = pl.gg_b[p];
  const std::int64_t neighbours[4][2] = {{a - 1, b}, {a + 1, b}, {a, b - 1}, {a, b + 1}};
  for (const auto& gh : neighbours) {
    const std::int64_t g = gh[0], h = gh[1];
    if (g < 0 || h >= ns || g >= h) continue;
    const auto ug = static_cast<std::uint32_t>(g), uh = static_cast<std::uint32_t>(h);
    if (st.seg_straw[ug] != st.seg_straw[a] || st.seg_straw[uh] != st.seg_straw[b] || st.adjacent(ug, uh)) continue;
    const std::int64_t q = pl.segment_pair_index(ug, uh);
    if (q < 0) continue;
    const auto uq = static_cast<std::size_t>(q);
    if (!pl.gg_active[uq] || pl.gg_contact[uq].hold != JointHold::neighbour) continue;
    pl.gg_shear[p] = pl.gg_shear[uq];
    return;
  }
}

// Obstacles (walls, bars) are steel of infinite mass and radius: m* is the body's (or the
// segment point's) mass, R* its radius; the kernels are sphere_obstacles and segment_obstacles.

// Local non-viscous damping (config.hpp, DampingSettings) of a body's contact (and internal)
// force or torque `f`, component by component: f_i − λ |f_i| sign(v_i). The sign is taken
// implicitly, at the velocity of the next half step, v + dt (f_total + d)/m (v the half-step
// velocity, d the damping; both half kicks use this force): where a damping of at most λ |f_i|
// stops the body within the step it only stops it (sign(0) is the interval [−1, 1], as for
// static friction), so a body at rest neither chatters nor creeps. `rest_i` =
// −(m v_i/dt + f_total_i) is the damping that stops it, f_total the undamped force on the body
// (gravity and the box's inertia included).
[[gnu::always_inline]] inline Vec3 local_damping(const Vec3& f, const Vec3& rest, double lambda) {
  Vec3 out;
  for (int k = 0; k < 3; ++k) {
    const double cap = lambda * std::abs(f[k]);
    out[k] = f[k] + std::clamp(rest[k], -cap, cap);
  }
  return out;
}

// Drops a pair's history when its surfaces have separated.
template <class... History>
void separate(std::uint8_t& active, History&... history) {
  if (active) {
    active = 0;
    (history.setZero(), ...);
  }
}

}  // namespace

// ---------------------------------------------------------------- forces

void compute_forces_team(SimulationState& s, double t_force, double history_dt) {
  const int team = team_size();
  const Vec3 g = s.g_effective(t_force);
  SphereStore& sp = s.spheres;
  StrawStore& st = s.straws;
  PairLists& pl = s.pairs;
  const std::size_t n = sp.size();
  const std::size_t ns = st.segment_count();
  const auto ni = static_cast<std::ptrdiff_t>(n);
  const auto nki = static_cast<std::ptrdiff_t>(st.straw_count());
  const ContactLaw& lw = s.law;
  const LateralPeriod period = s.period;
  const double drag = s.background_damping;
  const bool roll = sp.rolling;
  // Local damping: contact and internal forces are summed apart from the body forces.
  const bool local = s.config.damping.model == DampingModel::local;
  const double lambda = s.config.damping.local_coefficient;
  const double inv_dt = 1.0 / (history_dt > 0.0 ? history_dt : s.dt);  // a refresh judges with the run's step

  // Raw pointers in locals: the compiler need not reload them after every store.
  const Vec3* const q_x = sp.x.data();
  const Vec3* const q_v = sp.v.data();
  const Vec3* const q_w = sp.w.data();
  // The bodies' accelerations at the last step (their total forces, still held until the gathers
  // below overwrite them): normal_force (contact_law.hpp) predicts the next half step from them.
  const Vec3* const q_f = sp.force.data();
  const double* const q_inv_mass = sp.inv_mass.data();
  auto node_acceleration = [&st](std::uint32_t node) {
    return st.fixed[node] ? Vec3(Vec3::Zero()) : Vec3(st.node_inv_mass[node] * st.force[node]);
  };
  const double* const q_radius = sp.radius_m.data();
  const double* const q_mass = sp.mass_kg.data();
  const Material* const q_material = sp.material.data();
  const std::uint32_t* const q_start = pl.ss_start.data();
  const std::uint32_t* const q_j = pl.ss_j.data();
  std::uint8_t* const q_active = pl.ss_active.data();
  Vec3* const q_shear = pl.ss_shear.data();
  Vec3* const q_rolling = pl.ss_rolling.data();
  SpherePairForce* const q_force = pl.ss_force.data();
  const std::uint32_t* const q_rev_start = pl.ss_rev_start.data();
  const std::uint32_t* const q_rev = pl.ss_rev.data();

  ObstacleContacts oc;  // per thread, reused for every body
  std::vector<StrawContact> row;  // per thread: one sphere's sphere–segment contacts
  // 1. sphere–sphere pairs, by rows (static schedule: each pair always computed alike).
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const std::uint32_t p_end = q_start[i + 1];
    if (q_start[i] == p_end) continue;
    const Vec3 xi = q_x[i];
    const Vec3 vi = q_v[i];
    const Vec3 wi = q_w[i];
    const double ri = q_radius[i];
    const double mi = q_mass[i];
    const auto mat_i = q_material[i];
    for (std::uint32_t p = q_start[i]; p < p_end; ++p) {
      const std::uint32_t j = q_j[p];
      SpherePair c;
      if (!sphere_pair(period.minimum_image(xi - q_x[j]), ri, q_radius[j], mi, q_mass[j], c)) {
        if (roll) {
          separate(q_active[p], q_shear[p], q_rolling[p]);
        } else {
          separate(q_active[p], q_shear[p]);
        }
        continue;
      }
      q_active[p] = 1;
      const Vec3 vrel = vi - q_v[j] - (c.ai * wi + c.aj * q_w[j]).cross(c.geo.normal);
      const PairCoefficients& pc = lw.pair(mat_i, q_material[j]);
      const Vec3 arel = q_inv_mass[i] * q_f[i] - q_inv_mass[j] * q_f[j];
      const ContactForce cf = contact_force(lw, pc, c.geo, vrel, arel, c.m_eff, c.r_eff, q_shear[p], history_dt);
      // Torques: the force acts at x_i − a_i n on i and (reaction) at x_j + a_j n on j.
      SpherePairForce& out = q_force[p];
      out.force = cf.force;
      out.torque_i = -c.ai * c.geo.normal.cross(cf.force);
      out.lever_ratio = c.lever_ratio;
      if (roll && pc.rolling_friction > 0.0) {
        rolling_torque(pc, cf, c.geo.normal, wi - q_w[j], c.r_eff, q_rolling[p], history_dt);
        out.torque_i += q_rolling[p];
      }
    }
  }

  if (ns > 0) {
    // 2. sphere–segment pairs, by sphere rows: the row's contacts first, so that one that has
    //    crossed a joint takes its history along (hand_over_sphere_row), then their forces.
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      const std::uint32_t row_begin = pl.sg_start[i], row_end = pl.sg_start[i + 1];
      row.resize(row_end - row_begin);
      for (std::uint32_t p = row_begin; p < row_end; ++p) sphere_segment_pair(s, i, pl.sg_seg[p], row[p - row_begin]);
      hand_over_sphere_row(pl, st, row_begin, row_end, row.data(), roll);
      for (std::uint32_t p = row_begin; p < row_end; ++p) {
        const std::uint32_t seg = pl.sg_seg[p];
        const SphereSegmentPair& c = row[p - row_begin];
        if (c.hold != JointHold::here) {
          if (roll) {
            separate(pl.sg_active[p], pl.sg_shear[p], pl.sg_rolling[p]);
          } else {
            separate(pl.sg_active[p], pl.sg_shear[p]);
          }
          continue;
        }
        pl.sg_active[p] = 1;
        const std::uint32_t a = st.seg_node[seg];
        const double t = c.geo.t_b;
        const Vec3 lever = c.geo.point - sp.x[i];
        // The segment's lever to the contact point: the normal (from the segment towards the
        // kernel) passes through its axis, the point lies R − δ/2 out along it (straw.hpp).
        const Vec3 r_seg = (st.segment_radius_m(seg) - 0.5 * c.geo.overlap) * c.geo.normal;
        const Vec3 w_seg = st.segment_angular_velocity(seg, st.x[a + 1] - st.x[a]);
        const Vec3 v_sphere = sp.v[i] + sp.w[i].cross(lever);
        const Vec3 v_seg = (1.0 - t) * st.v[a] + t * st.v[a + 1] + w_seg.cross(r_seg);
        const PairCoefficients& pc = lw.pair(sp.material[i], Material::straw);
        const Vec3 a_seg = (1.0 - t) * node_acceleration(a) + t * node_acceleration(a + 1);
        const ContactForce cf = contact_force(lw, pc, c.geo, v_sphere - v_seg, q_inv_mass[i] * q_f[i] - a_seg, c.m_eff,
                                              c.r_eff, pl.sg_shear[p], history_dt);
        Vec3 torque = lever.cross(cf.force);
        Vec3 segment_moment = cf.force.cross(r_seg);  // r × (−F)
        if (roll && pc.rolling_friction > 0.0) {
          // Rolling relative to the segment, whose angular velocity is its chord's across its
          // axis and its spin about it; the reaction −M_r turns the segment (straw.hpp).
          rolling_torque(pc, cf, c.geo.normal, sp.w[i] - w_seg, c.r_eff, pl.sg_rolling[p], history_dt);
          torque += pl.sg_rolling[p];
          segment_moment -= pl.sg_rolling[p];
        }
        pl.sg_force[p] = {cf.force, torque, segment_moment, t};
      }
    }

    // 3. segment–segment pairs: every pair's contact first, then (the neighbours of a pair
    //    lie anywhere in the list) the hand-over at joints, then the forces.
    const auto nq = static_cast<std::ptrdiff_t>(pl.gg_a.size());
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t pp = 0; pp < nq; ++pp) {
      const auto p = static_cast<std::size_t>(pp);
      segment_pair(s, pl.gg_a[p], pl.gg_b[p], pl.gg_contact[p]);
    }
    s.barrier.arrive_and_wait(team);
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t pp = 0; pp < nq; ++pp) hand_over_segment_pair(pl, st, static_cast<std::size_t>(pp));
    s.barrier.arrive_and_wait(team);
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t pp = 0; pp < nq; ++pp) {
      const auto p = static_cast<std::size_t>(pp);
      const std::uint32_t sa = pl.gg_a[p], sb = pl.gg_b[p];
      const SegmentPair& c = pl.gg_contact[p];
      if (c.hold != JointHold::here) {
        separate(pl.gg_active[p], pl.gg_shear[p]);
        continue;
      }
      pl.gg_active[p] = 1;
      const std::uint32_t a = st.seg_node[sa], b = st.seg_node[sb];
      const double ta = c.geo.t_a, tb = c.geo.t_b;
      // Levers from each axis to the contact point, along the normal (from b towards a).
      const Vec3 r_a = -(st.segment_radius_m(sa) - 0.5 * c.geo.overlap) * c.geo.normal;
      const Vec3 r_b = (st.segment_radius_m(sb) - 0.5 * c.geo.overlap) * c.geo.normal;
      const Vec3 va = (1.0 - ta) * st.v[a] + ta * st.v[a + 1] +
                      st.segment_angular_velocity(sa, st.x[a + 1] - st.x[a]).cross(r_a);
      const Vec3 vb = (1.0 - tb) * st.v[b] + tb * st.v[b + 1] +
                      st.segment_angular_velocity(sb, st.x[b + 1] - st.x[b]).cross(r_b);
      const PairCoefficients& pc = lw.pair(Material::straw, Material::straw);
      const Vec3 arel = (1.0 - ta) * node_acceleration(a) + ta * node_acceleration(a + 1) -
                        (1.0 - tb) * node_acceleration(b) - tb * node_acceleration(b + 1);
      const ContactForce cf = contact_force(lw, pc, c.geo, va - vb, arel, c.m_eff, c.r_eff, pl.gg_shear[p], history_dt);
      pl.gg_force[p] = {cf.force, r_a.cross(cf.force), cf.force.cross(r_b), ta, tb};
    }
  }

  // Stages 1–3 fill disjoint buffers (nowait); the gathers below read all of them.
  s.barrier.arrive_and_wait(team);
  // 4. spheres: body forces, walls and bars, and the gather of their pairs in list order.
  //    (nowait: stages 5–6 touch only straw data.)
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const double mi = sp.mass_kg[i];
    const Vec3 body = mi * g + sp.external[i] - (drag * mi) * sp.v[i];
    Vec3 f = local ? Vec3(Vec3::Zero()) : body;  // with local damping: the contacts alone first
    Vec3 tq = Vec3::Zero();
    const int noc = sphere_obstacles(s.box, sp.x[i], sp.radius_m[i], oc);
    unsigned used = 0;
    SphereSlots& slots = sp.slots[i];
    for (int c = 0; c < noc; ++c) {
      const ContactGeometry& geo = oc[static_cast<std::size_t>(c)].geometry;
      bool fresh = false;
      const int k = claim_slot(slots, oc[static_cast<std::size_t>(c)].key, used, fresh);
      Vec3 scratch_shear = Vec3::Zero();
      Vec3 scratch_rolling = Vec3::Zero();
      Vec3& shear = k >= 0 ? slots[static_cast<std::size_t>(k)].shear : scratch_shear;
      const Vec3 lever = geo.point - sp.x[i];
      const Vec3 vrel = sp.v[i] + sp.w[i].cross(lever);
      const PairCoefficients& pc = lw.pair(sp.material[i], Material::steel);
      const ContactForce cf = contact_force(lw, pc, geo, vrel, q_inv_mass[i] * q_f[i], mi, sp.radius_m[i], shear, history_dt);
      f += cf.force;
      tq += lever.cross(cf.force);
      if (roll && pc.rolling_friction > 0.0) {
        Vec3& m_r = k >= 0 ? sp.slot_rolling[i][static_cast<std::size_t>(k)] : scratch_rolling;
        if (fresh) m_r.setZero();
        rolling_torque(pc, cf, geo.normal, sp.w[i], sp.radius_m[i], m_r, history_dt);
        tq += m_r;
      }
    }
    release_unused_slots(slots, used);
    for (std::uint32_t p = q_start[i]; p < q_start[i + 1]; ++p) {
      if (q_active[p]) {
        f += q_force[p].force;
        tq += q_force[p].torque_i;
      }
    }
    for (std::uint32_t k = q_rev_start[i]; k < q_rev_start[i + 1]; ++k) {
      const std::uint32_t p = q_rev[k];
      if (q_active[p]) {
        const SpherePairForce& pf = q_force[p];
        f -= pf.force;
        if (roll) {
          tq += pf.lever_ratio * (pf.torque_i - q_rolling[p]) - q_rolling[p];
        } else {
          tq += pf.lever_ratio * pf.torque_i;
        }
      }
    }
    if (ns > 0) {
      for (std::uint32_t p = pl.sg_start[i]; p < pl.sg_start[i + 1]; ++p) {
        if (pl.sg_active[p]) {
          f += pl.sg_force[p].force;
          tq += pl.sg_force[p].torque;
        }
      }
    }
    if (local) {
      const Vec3 rest_force = -((mi * inv_dt) * sp.v[i] + body + f);
      const Vec3 rest_torque = -((inv_dt / sp.inv_inertia[i]) * sp.w[i] + tq);
      f = body + local_damping(f, rest_force, lambda);
      tq = local_damping(tq, rest_torque, lambda);
    }
    sp.force[i] = f;
    sp.torque[i] = tq;
  }

  if (ns > 0) {
    // 5. a segment: walls and bars, and the gather of its pairs, as forces on the two nodes
    //    and a moment about the axis point, which becomes spin torque and node couple.
    auto segment_forces = [&](std::uint32_t seg) {
      const std::uint32_t a = st.seg_node[seg];
      Vec3 fa = Vec3::Zero();
      Vec3 fb = Vec3::Zero();
      Vec3 moment = Vec3::Zero();
      const Vec3 d = st.x[a + 1] - st.x[a];
      const int noc = segment_obstacles(s.box, st, seg, lw.force_exponent(), oc);
      unsigned used = 0;
      SegmentSlots& slots = st.seg_slots[seg];
      const double R = st.segment_radius_m(seg);
      const Vec3 w_seg = noc > 0 ? st.segment_angular_velocity(seg, d) : Vec3(Vec3::Zero());
      for (int c = 0; c < noc; ++c) {
        const ContactGeometry& geo = oc[static_cast<std::size_t>(c)].geometry;
        bool fresh = false;
        const int k = claim_slot(slots, oc[static_cast<std::size_t>(c)].key, used, fresh);
        ObstacleSlot scratch;
        ObstacleSlot& h = k >= 0 ? slots[static_cast<std::size_t>(k)] : scratch;
        const double t = geo.t_a;
        const Vec3 r = -(R - 0.5 * geo.overlap) * geo.normal;  // the normal points from the obstacle to the axis
        const Vec3 vrel = (1.0 - t) * st.v[a] + t * st.v[a + 1] + w_seg.cross(r);
        const PairCoefficients& pc = lw.pair(Material::straw, Material::steel);
        const Vec3 arel = (1.0 - t) * node_acceleration(a) + t * node_acceleration(a + 1);
        const ContactForce cf = contact_force(lw, pc, geo, vrel, arel, st.segment_point_mass(seg, t), R, h.shear, history_dt);
        fa += (1.0 - t) * cf.force;
        fb += t * cf.force;
        moment += r.cross(cf.force);
      }
      release_unused_slots(slots, used);
      for (std::uint32_t k = pl.sg_rev_start[seg]; k < pl.sg_rev_start[seg + 1]; ++k) {
        const std::uint32_t p = pl.sg_rev[k];
        if (pl.sg_active[p]) {
          const double t = pl.sg_force[p].t;
          fa -= (1.0 - t) * pl.sg_force[p].force;
          fb -= t * pl.sg_force[p].force;
          moment += pl.sg_force[p].segment_moment;
        }
      }
      for (std::uint32_t k = pl.gg_rev_start[seg]; k < pl.gg_rev_start[seg + 1]; ++k) {
        const std::uint32_t e = pl.gg_rev[k];
        const std::uint32_t p = e >> 1;
        if (!pl.gg_active[p]) continue;
        const SegmentPairForce& pf = pl.gg_force[p];
        if (e & 1u) {
          fa -= (1.0 - pf.t_b) * pf.force;
          fb -= pf.t_b * pf.force;
          moment += pf.moment_b;
        } else {
          fa += (1.0 - pf.t_a) * pf.force;
          fb += pf.t_a * pf.force;
          moment += pf.moment_a;
        }
      }
      // The axial part M·û turns the spin; the part across, M⟂, is the couple (M⟂ × d)/|d|²
      // on the end node and its opposite on the first (straw.hpp). (M⟂ × d = M × d.)
      const double d2 = d.squaredNorm();
      double axial = 0.0;
      if (d2 > 0.0 && (moment.x() != 0.0 || moment.y() != 0.0 || moment.z() != 0.0)) {
        const double inv_len = 1.0 / std::sqrt(d2);
        axial = inv_len * moment.dot(d);
        const Vec3 couple = (inv_len * inv_len) * moment.cross(d);
        fa -= couple;
        fb += couple;
      }
      st.seg_fa[seg] = fa;
      st.seg_fb[seg] = fb;
      st.seg_spin_torque[seg] = axial;
    };

    // 6. straws, one at a time: its segments (5.), then the node forces = gravity + external +
    //    contacts + internal springs. (nowait: what follows in the team reads only the forces of
    //    its own share, integrator.hpp; the end of the parallel region is the barrier.)
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t kk = 0; kk < nki; ++kk) {
      const StrawModel& m = st.models[static_cast<std::size_t>(kk)];
      const std::uint32_t first = m.first_node;
      const std::uint32_t seg0 = first - static_cast<std::uint32_t>(kk);  // straws' segments are contiguous
      for (std::uint32_t seg = seg0; seg + 1 < seg0 + m.node_count; ++seg) segment_forces(seg);
      auto body_force = [&](std::uint32_t node) {
        return Vec3(st.node_mass_kg[node] * g + st.external[node] - (drag * st.node_mass_kg[node]) * st.v[node]);
      };
      for (std::uint32_t j = 0; j < m.node_count; ++j) {
        const std::uint32_t node = first + j;
        Vec3 f = local ? Vec3(Vec3::Zero()) : body_force(node);  // with local damping: contacts and springs first
        if (j > 0) f += st.seg_fb[seg0 + j - 1];
        if (j + 1 < m.node_count) f += st.seg_fa[seg0 + j];
        st.force[node] = f;
        st.spin_torque[node] = j + 1 < m.node_count ? st.seg_spin_torque[seg0 + j] : 0.0;
      }
      const StrawState state{&st.x[first], &st.v[first], &st.spin[first], &st.twist[first]};
      add_straw_internal_forces(m, state, &st.force[first]);
      if (local) {
        for (std::uint32_t j = 0; j < m.node_count; ++j) {
          const std::uint32_t node = first + j;
          const Vec3 body = body_force(node);
          const Vec3 rest = -((st.node_mass_kg[node] * inv_dt) * st.v[node] + body + st.force[node]);
          st.force[node] = body + local_damping(st.force[node], rest, lambda);
          // The spin torque (its contacts; the torsion springs are integrated with the spins
          // and keep only their own damping) like a kernel's torque.
          const double torque = st.spin_torque[node];
          const double cap = lambda * std::abs(torque);
          const double rest_torque = -((m.spin_inertia * inv_dt) * st.spin_rate[node] + torque);
          if (j + 1 < m.node_count) st.spin_torque[node] = torque + std::clamp(rest_torque, -cap, cap);
        }
      }
    }
  }
}

void compute_forces(SimulationState& s, double t_force, double history_dt) {
#pragma omp parallel num_threads(s.threads)
  compute_forces_team(s, t_force, history_dt);
}

// ---------------------------------------------------------------- energy

double contact_energy_j(const SimulationState& s) {
  const SphereStore& sp = s.spheres;
  const StrawStore& st = s.straws;
  const PairLists& pl = s.pairs;
  const ContactLaw& lw = s.law;
  auto energy = [&lw](Material a, Material b, const ContactGeometry& geo, double r_eff) {
    return normal_spring(lw, lw.pair(a, b), geo.overlap, r_eff).energy_j;
  };
  double e = 0.0;
  ObstacleContacts oc;
  for (std::size_t i = 0; i < sp.size(); ++i) {
    const int noc = sphere_obstacles(s.box, sp.x[i], sp.radius_m[i], oc);
    for (int c = 0; c < noc; ++c) {
      e += energy(sp.material[i], Material::steel, oc[static_cast<std::size_t>(c)].geometry, sp.radius_m[i]);
    }
    for (std::uint32_t p = pl.ss_start[i]; p < pl.ss_start[i + 1]; ++p) {
      const std::uint32_t j = pl.ss_j[p];
      SpherePair c;
      if (sphere_pair(s.period.minimum_image(sp.x[i] - sp.x[j]), sp.radius_m[i], sp.radius_m[j], sp.mass_kg[i],
                      sp.mass_kg[j], c)) {
        e += energy(sp.material[i], sp.material[j], c.geo, c.r_eff);
      }
    }
    if (st.segment_count() == 0) continue;
    for (std::uint32_t p = pl.sg_start[i]; p < pl.sg_start[i + 1]; ++p) {
      SphereSegmentPair c;
      if (sphere_segment_pair(s, i, pl.sg_seg[p], c) == JointHold::here) {
        e += energy(sp.material[i], Material::straw, c.geo, c.r_eff);
      }
    }
  }
  for (std::uint32_t seg = 0; seg < st.segment_count(); ++seg) {
    const int noc = segment_obstacles(s.box, st, seg, s.law.force_exponent(), oc);
    for (int c = 0; c < noc; ++c) {
      e += energy(Material::straw, Material::steel, oc[static_cast<std::size_t>(c)].geometry, st.segment_radius_m(seg));
    }
  }
  for (std::size_t p = 0; p < pl.gg_a.size(); ++p) {
    SegmentPair c;
    if (segment_pair(s, pl.gg_a[p], pl.gg_b[p], c) == JointHold::here) {
      e += energy(Material::straw, Material::straw, c.geo, c.r_eff);
    }
  }
  return e;
}

}  // namespace winnow::engine
