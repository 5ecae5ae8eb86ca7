// SPDX-License-Identifier: MIT
#include "winnow/engine/simulation.hpp"

#include "validation.hpp"
#include "winnow/engine/box.hpp"
#include "winnow/engine/contact_geometry.hpp"
#include "winnow/engine/contact_law.hpp"
#include "winnow/engine/neighbour_grid.hpp"
#include "winnow/engine/straw.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace winnow::engine {

namespace {

/// Tangential history of one contact with a wall or bar, kept in the body. A body has a few
/// slots; a contact that finds none free (more simultaneous wall/bar contacts than slots) acts
/// without history for that step. Rolling histories of spheres sit in a parallel array that
/// exists only when some pair has rolling resistance.
struct ObstacleSlot {
  ObstacleKey key = no_obstacle;
  Vec3 shear = Vec3::Zero();
};
constexpr int sphere_slot_count = 3;
constexpr int segment_slot_count = 6;
using SphereSlots = std::array<ObstacleSlot, sphere_slot_count>;
using SegmentSlots = std::array<ObstacleSlot, segment_slot_count>;
using SphereSlotRolling = std::array<Vec3, sphere_slot_count>;

struct ObstacleContact {
  ContactGeometry geometry;
  ObstacleKey key = no_obstacle;
  bool bar = false;
};
constexpr int max_obstacle_contacts = 16;
using ObstacleContacts = std::array<ObstacleContact, max_obstacle_contacts>;

/// Force and torque on the first sphere of a sphere–sphere pair. The second gets −force and the
/// torque lever_ratio · (torque_i − M_r) − M_r (same lever direction, its own lever length
/// a_j = lever_ratio · a_i; M_r the rolling torque, 0 without rolling resistance).
struct SpherePairForce {
  Vec3 force;
  Vec3 torque_i;
  double lever_ratio;
};
/// Force and torque on the sphere of a sphere–segment pair, and the segment's axis parameter.
struct SphereSegmentForce {
  Vec3 force;
  Vec3 torque;
  double t;
};
/// Force on the first segment of a segment–segment pair and the two axis parameters.
struct SegmentPairForce {
  Vec3 force;
  double t_a;
  double t_b;
};

template <class T>
std::size_t bytes_of(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

// Keeps the deeper of two bar contacts with the same normal (a body on a bar crossing).
int drop_duplicate_bar_contacts(ObstacleContacts& c, int n) {
  int kept = 0;
  for (int a = 0; a < n; ++a) {
    bool drop = false;
    if (c[static_cast<std::size_t>(a)].bar) {
      for (int b = 0; b < n && !drop; ++b) {
        if (b == a || !c[static_cast<std::size_t>(b)].bar) continue;
        const ContactGeometry& ga = c[static_cast<std::size_t>(a)].geometry;
        const ContactGeometry& gb = c[static_cast<std::size_t>(b)].geometry;
        if (ga.normal.dot(gb.normal) > 0.999) {
          drop = gb.overlap > ga.overlap || (gb.overlap == ga.overlap && b < a);
        }
      }
    }
    if (!drop) c[static_cast<std::size_t>(kept++)] = c[static_cast<std::size_t>(a)];
  }
  return kept;
}

// Index of the slot holding `key` (claiming a free one, history zeroed), or −1 if none is free.
// A newly claimed slot is reported through `fresh`.
template <std::size_t N>
int claim_slot(std::array<ObstacleSlot, N>& slots, ObstacleKey key, unsigned& used, bool& fresh) {
  fresh = false;
  for (std::size_t i = 0; i < N; ++i) {
    if (slots[i].key == key) {
      used |= 1u << i;
      return static_cast<int>(i);
    }
  }
  for (std::size_t i = 0; i < N; ++i) {
    if (slots[i].key == no_obstacle && !(used & (1u << i))) {
      slots[i] = ObstacleSlot{key, Vec3::Zero()};
      used |= 1u << i;
      fresh = true;
      return static_cast<int>(i);
    }
  }
  return -1;
}

template <std::size_t N>
void release_unused_slots(std::array<ObstacleSlot, N>& slots, unsigned used) {
  for (std::size_t i = 0; i < N; ++i) {
    if (!(used & (1u << i))) slots[i].key = no_obstacle;
  }
}

std::uint64_t segment_key(std::uint32_t straw_id, std::uint32_t local) {
  return (static_cast<std::uint64_t>(straw_id) << 20) | local;
}

}  // namespace

struct Simulation::State {
  SimulationConfig config;
  ContactLaw law;
  Box box;
  double dt = 0.0;
  double time = 0.0;
  std::uint64_t steps = 0;
  int threads = 1;
  double skin = 0.0;
  double background_damping = 0.0;
  bool periodic = false;
  double length_x = 0.0;
  double length_y = 0.0;
  bool need_rebuild = true;
  std::uint32_t next_sphere_id = 0;
  std::uint32_t next_straw_id = 0;
  // Smallest radius of any body so far: a body that moves further than this in one step has
  // run away (a numerical instability), see check_state().
  double min_radius = std::numeric_limits<double>::infinity();
  // One two-node straw per distinct (properties, rest length) added so far, to re-check the time
  // step when the box motion changes (set_oscillation).
  std::vector<StrawSpec> straw_templates;

  // Spheres, in storage order (reordered by cell at each rebuild).
  std::vector<Vec3> sx, sv, sw, sf, st, s_ext, s_build;
  std::vector<double> s_radius, s_mass, s_inv_mass, s_inv_inertia;
  std::vector<std::uint32_t> s_id;
  std::vector<Material> s_material;
  std::vector<SphereSlots> s_slots;
  std::vector<SphereSlotRolling> s_slot_rolling;  // only with rolling resistance
  bool rolling = false;                           // some pair has rolling resistance
  std::vector<std::uint32_t> s_cell;  // scratch for the reorder

  // Straws and their nodes (contiguous per straw) and segments.
  std::vector<StrawModel> straws;
  std::vector<std::uint32_t> straw_id;
  std::vector<double> straw_mass;
  std::vector<Vec3> nx, nv, nf, n_ext, n_build;
  std::vector<double> n_mass, n_inv_mass;
  std::vector<std::uint8_t> n_fixed;
  std::vector<std::uint32_t> seg_node, seg_straw, seg_local;
  std::vector<std::uint8_t> seg_last;  // segment's end node is the straw's last node
  std::vector<std::uint64_t> seg_key;
  std::vector<SegmentSlots> seg_slots;
  std::vector<Vec3> seg_fa, seg_fb, seg_mid;

  // Neighbour lists (half lists) with their history and force buffers.
  NeighbourGrid sphere_grid, segment_grid;
  std::vector<std::uint32_t> ss_start, ss_j, ss_rev_start, ss_rev;
  std::vector<Vec3> ss_shear, ss_rolling;
  std::vector<std::uint8_t> ss_active;
  std::vector<SpherePairForce> ss_force;
  std::vector<std::uint32_t> list_sphere_id;  // ids at list build, by build-time storage index
  std::vector<std::uint32_t> sg_start, sg_seg, sg_rev_start, sg_rev;
  std::vector<Vec3> sg_shear;
  std::vector<std::uint8_t> sg_active;
  std::vector<SphereSegmentForce> sg_force;
  std::vector<std::uint32_t> gg_a, gg_b, gg_rev_start, gg_rev;
  std::vector<Vec3> gg_shear;
  std::vector<std::uint8_t> gg_active;
  std::vector<SegmentPairForce> gg_force;
  std::vector<std::uint64_t> list_seg_key;
  // Scratch for rebuilds (kept to avoid allocation).
  std::vector<std::uint32_t> new_start, new_j, new_a, new_b;
  std::vector<Vec3> new_shear, new_rolling;
  std::vector<std::uint8_t> new_active;
  std::vector<std::int32_t> old_row_of_id;

  // ---------------------------------------------------------------- geometry helpers
  [[nodiscard]] Vec3 minimum_image(Vec3 d) const {
    if (periodic) {
      d.x() -= length_x * std::nearbyint(d.x() / length_x);
      d.y() -= length_y * std::nearbyint(d.y() / length_y);
    }
    return d;
  }
  [[nodiscard]] std::size_t segment_count() const { return seg_node.size(); }
  [[nodiscard]] Vec3 g_effective(double t) const {
    return config.gravity_m_per_s2 - Vec3(0.0, 0.0, box.acceleration_m_per_s2(t));
  }
  [[nodiscard]] double segment_point_mass(std::uint32_t seg, double t) const {
    const std::uint32_t a = seg_node[seg];
    const double inv = (1.0 - t) * (1.0 - t) / n_mass[a] + t * t / n_mass[a + 1];
    return 1.0 / inv;
  }

  int sphere_obstacles(const Vec3& x, double r, ObstacleContacts& out) const {
    int n = 0;
    for (const Box::Wall& w : box.walls()) {
      if (auto g = sphere_plane_contact(x, r, w.point, w.normal)) out[static_cast<std::size_t>(n++)] = {*g, w.key, false};
    }
    const GratingSettings& gr = config.box.grating;
    if (gr.enabled && x.z() - r < 0.0 && x.z() + r > -gr.bar_width_m) {
      for (int axis = 0; axis < 2; ++axis) {
        const double u = axis == 0 ? x.y() : x.x();
        long k0 = 0, k1 = 0;
        box.bar_range(axis, u, r, k0, k1);
        for (long k = k0; k <= k1 && n < max_obstacle_contacts; ++k) {
          if (auto g = sphere_bar_contact(x, r, box.bar(axis, k))) {
            out[static_cast<std::size_t>(n++)] = {*g, Box::bar_key(axis, k), true};
          }
        }
      }
      n = drop_duplicate_bar_contacts(out, n);
    }
    return n;
  }

  int segment_obstacles(std::uint32_t seg, ObstacleContacts& out) const {
    const std::uint32_t a = seg_node[seg];
    const Vec3& p0 = nx[a];
    const Vec3& p1 = nx[a + 1];
    const double R = straws[seg_straw[seg]].radius_m;
    const bool interior_end = !seg_last[seg];
    int n = 0;
    auto keep = [&](const ContactGeometry& g) { return !(interior_end && g.t_a >= 1.0); };
    for (const Box::Wall& w : box.walls()) {
      if (auto g = segment_plane_contact(p0, p1, R, w.point, w.normal); g && keep(*g)) {
        out[static_cast<std::size_t>(n++)] = {*g, w.key, false};
      }
    }
    const GratingSettings& gr = config.box.grating;
    if (gr.enabled && std::min(p0.z(), p1.z()) - R < 0.0 && std::max(p0.z(), p1.z()) + R > -gr.bar_width_m) {
      for (int axis = 0; axis < 2; ++axis) {
        const int across = axis == 0 ? 1 : 0;
        const double u = 0.5 * (p0[across] + p1[across]);
        const double reach = 0.5 * std::abs(p1[across] - p0[across]) + R;
        long k0 = 0, k1 = 0;
        box.bar_range(axis, u, reach, k0, k1);
        for (long k = k0; k <= k1 && n < max_obstacle_contacts; ++k) {
          if (auto g = segment_bar_contact(p0, p1, R, box.bar(axis, k)); g && keep(*g)) {
            out[static_cast<std::size_t>(n++)] = {*g, Box::bar_key(axis, k), true};
          }
        }
      }
      n = drop_duplicate_bar_contacts(out, n);
    }
    return n;
  }

  // ---------------------------------------------------------------- bodies
  void add_sphere(const SphereSpec& s) {
    min_radius = std::min(min_radius, s.radius_m);
    sx.push_back(s.position);
    if (periodic) wrap(sx.back());
    sv.push_back(s.velocity);
    sw.push_back(s.angular_velocity);
    sf.push_back(Vec3::Zero());
    st.push_back(Vec3::Zero());
    s_ext.push_back(Vec3::Zero());
    s_build.push_back(sx.back());
    s_radius.push_back(s.radius_m);
    s_mass.push_back(s.mass_kg);
    s_inv_mass.push_back(1.0 / s.mass_kg);
    s_inv_inertia.push_back(1.0 / (0.4 * s.mass_kg * s.radius_m * s.radius_m));
    s_id.push_back(next_sphere_id++);
    s_material.push_back(s.material);
    s_slots.emplace_back();
    if (rolling) s_slot_rolling.push_back({Vec3::Zero(), Vec3::Zero(), Vec3::Zero()});
  }

  void add_straw(const StrawSpec& s) {
    const double l = detail::straw_rest_length_m(s);
    min_radius = std::min(min_radius, s.properties.outer_radius_m);
    remember_straw_template(s.properties, l);
    const auto first = static_cast<std::uint32_t>(nx.size());
    const auto count = static_cast<std::uint32_t>(s.nodes.size());
    StrawModel m = make_straw_model(s.properties, l, first, count);
    straws.push_back(m);
    straw_id.push_back(next_straw_id++);
    straw_mass.push_back(s.properties.unit_mass_kg_per_m * l * static_cast<double>(count - 1));
    for (std::uint32_t j = 0; j < count; ++j) {
      nx.push_back(s.nodes[j]);
      nv.push_back(s.velocities.empty() ? Vec3::Zero() : s.velocities[j]);
      nf.push_back(Vec3::Zero());
      n_ext.push_back(Vec3::Zero());
      n_build.push_back(s.nodes[j]);
      const double mass = (j == 0 || j + 1 == count) ? 0.5 * m.node_mass_kg : m.node_mass_kg;
      n_mass.push_back(mass);
      n_inv_mass.push_back(1.0 / mass);
      n_fixed.push_back(0);
    }
    index_segments();
  }

  void remember_straw_template(const StrawProperties& p, double l) {
    for (const StrawSpec& t : straw_templates) {
      const StrawProperties& q = t.properties;
      if (q.outer_radius_m == p.outer_radius_m && q.wall_m == p.wall_m && q.unit_mass_kg_per_m == p.unit_mass_kg_per_m &&
          q.tensile_modulus_pa == p.tensile_modulus_pa && q.bending_modulus_pa == p.bending_modulus_pa &&
          q.shear_modulus_pa == p.shear_modulus_pa && q.damping_ratio == p.damping_ratio && t.nodes[1].x() == l) {
        return;
      }
    }
    StrawSpec t;
    t.nodes = {Vec3::Zero(), Vec3(l, 0.0, 0.0)};
    t.properties = p;
    straw_templates.push_back(std::move(t));
  }

  void index_segments() {
    seg_node.clear();
    seg_straw.clear();
    seg_local.clear();
    seg_last.clear();
    seg_key.clear();
    for (std::size_t k = 0; k < straws.size(); ++k) {
      const StrawModel& m = straws[k];
      for (std::uint32_t j = 0; j + 1 < m.node_count; ++j) {
        seg_node.push_back(m.first_node + j);
        seg_straw.push_back(static_cast<std::uint32_t>(k));
        seg_local.push_back(j);
        seg_last.push_back(j + 2 == m.node_count ? 1 : 0);
        seg_key.push_back(segment_key(straw_id[k], j));
      }
    }
    // Slots follow their segment key (segments are only ever removed, in order).
    std::vector<SegmentSlots> slots(seg_node.size());
    std::size_t old = 0;
    for (std::size_t g = 0; g < seg_node.size(); ++g) {
      while (old < list_slot_key.size() && list_slot_key[old] != seg_key[g]) ++old;
      if (old < list_slot_key.size()) slots[g] = seg_slots[old++];
    }
    seg_slots = std::move(slots);
    list_slot_key = seg_key;
    seg_fa.assign(seg_node.size(), Vec3::Zero());
    seg_fb.assign(seg_node.size(), Vec3::Zero());
    seg_mid.assign(seg_node.size(), Vec3::Zero());
    need_rebuild = true;
  }
  std::vector<std::uint64_t> list_slot_key;

  void wrap(Vec3& x) const {
    x.x() -= length_x * std::floor(x.x() / length_x);
    x.y() -= length_y * std::floor(x.y() / length_y);
  }

  // ---------------------------------------------------------------- neighbour search
  struct Lists {
    std::vector<std::uint32_t>* ss_start;
    std::vector<std::uint32_t>* ss_j;
    std::vector<std::uint32_t>* sg_start;
    std::vector<std::uint32_t>* sg_seg;
    std::vector<std::uint32_t>* gg_a;
    std::vector<std::uint32_t>* gg_b;
  };

  // Lays both grids over the bodies' current extent and computes the segment midpoints.
  void setup_grids(NeighbourGrid& sgrid, NeighbourGrid& ggrid, std::vector<Vec3>& mids) const {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 hi = -lo;
    for (const Vec3& x : sx) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    mids.resize(segment_count());
    double reach = 0.0;  // largest half length + radius of a segment, as it is now
    for (std::size_t g = 0; g < segment_count(); ++g) {
      const std::uint32_t a = seg_node[g];
      Vec3 mid = 0.5 * (nx[a] + nx[a + 1]);
      reach = std::max(reach, 0.5 * (nx[a + 1] - nx[a]).norm() + straws[seg_straw[g]].radius_m);
      if (periodic) wrap(mid);
      mids[g] = mid;
      lo = lo.cwiseMin(mid);
      hi = hi.cwiseMax(mid);
    }
    if (!(lo.z() <= hi.z())) {
      lo.setZero();
      hi.setZero();
    }
    for (int a = 0; a < 2; ++a) {
      const double len = a == 0 ? length_x : length_y;
      if (periodic) {
        lo[a] = 0.0;
        hi[a] = len;
      } else {
        lo[a] = std::max(lo[a], 0.0);
        hi[a] = std::min(std::max(hi[a], lo[a]), len);
      }
    }
    double r_max = 0.0;
    for (double r : s_radius) r_max = std::max(r_max, r);
    const std::array<bool, 3> per{periodic, periodic, false};
    sgrid.setup(lo, hi, per, 2.0 * r_max + skin, std::max<std::size_t>(2 * sx.size() + 64, 64));
    const double seg_cell = std::max(2.0 * reach, reach + r_max) + skin;
    ggrid.setup(lo, hi, per, seg_cell, std::max<std::size_t>(2 * segment_count() + 64, 64));
  }

  // Sorts the spheres by grid cell (stable), carrying every per-sphere array.
  void reorder_spheres() {
    const std::size_t n = sx.size();
    s_cell.resize(n);
    for (std::size_t i = 0; i < n; ++i) s_cell[i] = sphere_grid.cell_of(sx[i]);
    sphere_grid.bin_cells(s_cell.data(), n);
    const std::vector<std::uint32_t>& order = sphere_grid.items();  // new → old
    auto permute = [&](auto& v) {
      using V = std::remove_reference_t<decltype(v)>;
      V tmp(v.size());
      for (std::size_t i = 0; i < n; ++i) tmp[i] = v[order[i]];
      v.swap(tmp);
    };
    permute(sx);
    permute(sv);
    permute(sw);
    permute(sf);
    permute(st);
    permute(s_ext);
    permute(s_radius);
    permute(s_mass);
    permute(s_inv_mass);
    permute(s_inv_inertia);
    permute(s_id);
    permute(s_material);
    permute(s_slots);
    if (rolling) permute(s_slot_rolling);
    // After the sort, storage index i is the i-th item of the grid: rebin as identity.
    for (std::size_t i = 0; i < n; ++i) s_cell[i] = sphere_grid.cell_of(sx[i]);
    sphere_grid.bin_cells(s_cell.data(), n);
  }

  [[nodiscard]] bool sphere_pair_near(std::size_t i, std::size_t j) const {
    const Vec3 d = minimum_image(sx[i] - sx[j]);
    const double reach = s_radius[i] + s_radius[j] + skin;
    return d.squaredNorm() < reach * reach;
  }
  [[nodiscard]] bool sphere_segment_near(std::size_t i, std::uint32_t g) const {
    const std::uint32_t a = seg_node[g];
    const Vec3 shift = minimum_image(sx[i] - 0.5 * (nx[a] + nx[a + 1])) - (sx[i] - 0.5 * (nx[a] + nx[a + 1]));
    const Vec3 p0 = nx[a] - shift;
    const Vec3 d = nx[a + 1] - nx[a];
    const double t = closest_parameter_on_segment(sx[i], p0, d);
    const double reach = s_radius[i] + straws[seg_straw[g]].radius_m + skin;
    return (sx[i] - (p0 + t * d)).squaredNorm() < reach * reach;
  }
  [[nodiscard]] bool segments_adjacent(std::uint32_t g, std::uint32_t h) const {
    if (seg_straw[g] != seg_straw[h]) return false;
    const std::uint32_t a = seg_local[g], b = seg_local[h];
    return (a > b ? a - b : b - a) <= 1;
  }
  [[nodiscard]] bool segment_pair_near(std::uint32_t g, std::uint32_t h) const {
    if (segments_adjacent(g, h)) return false;
    const std::uint32_t a = seg_node[g], b = seg_node[h];
    const Vec3 ma = 0.5 * (nx[a] + nx[a + 1]);
    const Vec3 mb = 0.5 * (nx[b] + nx[b + 1]);
    const Vec3 shift = minimum_image(ma - mb) - (ma - mb);  // add to b to bring it near a... (−shift)
    const Vec3 q0 = nx[b] - shift;
    const Vec3 q1 = nx[b + 1] - shift;
    const Vec3 d1 = nx[a + 1] - nx[a];
    const Vec3 d2 = q1 - q0;
    const SegmentClosestPoints cp = segment_closest_points(nx[a], d1, q0, d2);
    const double reach = straws[seg_straw[g]].radius_m + straws[seg_straw[h]].radius_m + skin;
    return ((nx[a] + cp.s * d1) - (q0 + cp.t * d2)).squaredNorm() < reach * reach;
  }

  // Grid search at the current positions (grids set up and binned: spheres by storage index,
  // segments by midpoint).
  void search(const NeighbourGrid& sgrid, const NeighbourGrid& ggrid, const std::vector<Vec3>& mids,
              const Lists& out) const {
    const std::size_t n = sx.size();
    const std::size_t ns = segment_count();
    out.ss_start->assign(n + 1, 0);
    out.ss_j->clear();
    std::array<std::uint32_t, 27> cells{};
    const std::vector<std::uint32_t>& sitems = sgrid.items();
    for (std::size_t i = 0; i < n; ++i) {
      const int nc = sgrid.neighbour_cells(sgrid.cell_of(sx[i]), cells);
      const std::size_t row_begin = out.ss_j->size();
      for (int c = 0; c < nc; ++c) {
        const std::uint32_t cell = cells[static_cast<std::size_t>(c)];
        for (std::uint32_t k = sgrid.begin(cell); k < sgrid.end(cell); ++k) {
          const std::uint32_t j = sitems[k];
          if (j > i && sphere_pair_near(i, j)) out.ss_j->push_back(j);
        }
      }
      std::sort(out.ss_j->begin() + static_cast<std::ptrdiff_t>(row_begin), out.ss_j->end());
      (*out.ss_start)[i + 1] = static_cast<std::uint32_t>(out.ss_j->size());
    }
    out.sg_start->assign(n + 1, 0);
    out.sg_seg->clear();
    out.gg_a->clear();
    out.gg_b->clear();
    if (ns == 0) return;
    // Bounding sphere of each segment's capsule about its midpoint (half length + radius): a
    // candidate whose bounding spheres are further apart than the skin cannot pass the exact
    // capsule test, so it is rejected before the closest-point computation (same lists).
    std::vector<double> bound(ns);
    for (std::size_t g = 0; g < ns; ++g) {
      const std::uint32_t a = seg_node[g];
      bound[g] = 0.5 * (nx[a + 1] - nx[a]).norm() + straws[seg_straw[g]].radius_m;
    }
    constexpr double bound_margin = 1.0 + 1e-9;  // keep borderline pairs for the exact test
    const std::vector<std::uint32_t>& gitems = ggrid.items();
    for (std::size_t i = 0; i < n; ++i) {
      const int nc = ggrid.neighbour_cells(ggrid.cell_of(sx[i]), cells);
      const std::size_t row_begin = out.sg_seg->size();
      for (int c = 0; c < nc; ++c) {
        const std::uint32_t cell = cells[static_cast<std::size_t>(c)];
        for (std::uint32_t k = ggrid.begin(cell); k < ggrid.end(cell); ++k) {
          const std::uint32_t g = gitems[k];
          const double far = (s_radius[i] + bound[g] + skin) * bound_margin;
          if (minimum_image(sx[i] - mids[g]).squaredNorm() > far * far) continue;
          if (sphere_segment_near(i, g)) out.sg_seg->push_back(g);
        }
      }
      std::sort(out.sg_seg->begin() + static_cast<std::ptrdiff_t>(row_begin), out.sg_seg->end());
      (*out.sg_start)[i + 1] = static_cast<std::uint32_t>(out.sg_seg->size());
    }
    for (std::uint32_t g = 0; g < ns; ++g) {
      const int nc = ggrid.neighbour_cells(ggrid.cell_of(mids[g]), cells);
      const std::size_t row_begin = out.gg_b->size();
      for (int c = 0; c < nc; ++c) {
        const std::uint32_t cell = cells[static_cast<std::size_t>(c)];
        for (std::uint32_t k = ggrid.begin(cell); k < ggrid.end(cell); ++k) {
          const std::uint32_t h = gitems[k];
          if (h <= g) continue;
          const double far = (bound[g] + bound[h] + skin) * bound_margin;
          if (minimum_image(mids[g] - mids[h]).squaredNorm() > far * far) continue;
          if (segment_pair_near(g, h)) out.gg_b->push_back(h);
        }
      }
      std::sort(out.gg_b->begin() + static_cast<std::ptrdiff_t>(row_begin), out.gg_b->end());
      out.gg_a->resize(out.gg_b->size(), g);
    }
  }

  // Full rebuild: reorder spheres, search, carry the contact history over, reverse indices.
  void rebuild() {
    setup_grids(sphere_grid, segment_grid, seg_mid);
    reorder_spheres();
    segment_grid.bin(seg_mid.data(), segment_count());
    std::vector<std::uint32_t> sg_start_new, sg_seg_new;
    search(sphere_grid, segment_grid, seg_mid, Lists{&new_start, &new_j, &sg_start_new, &sg_seg_new, &new_a, &new_b});
    transfer_sphere_history();
    transfer_segment_history(sg_start_new, sg_seg_new);
    build_reverse_indices();
    s_build = sx;
    n_build = nx;
    list_sphere_id = s_id;
    list_seg_key = seg_key;
    need_rebuild = false;
  }

  void transfer_sphere_history() {
    const std::size_t n = sx.size();
    std::uint32_t max_id = 0;
    for (std::uint32_t id : list_sphere_id) max_id = std::max(max_id, id);
    for (std::uint32_t id : s_id) max_id = std::max(max_id, id);
    old_row_of_id.assign(static_cast<std::size_t>(max_id) + 1, -1);
    for (std::size_t r = 0; r < list_sphere_id.size(); ++r) old_row_of_id[list_sphere_id[r]] = static_cast<std::int32_t>(r);
    const std::size_t np = new_j.size();
    new_shear.assign(np, Vec3::Zero());
    if (rolling) new_rolling.assign(np, Vec3::Zero());
    new_active.assign(np, 0);
    const bool have_old = !ss_start.empty() && ss_start.size() == list_sphere_id.size() + 1;
    if (have_old) {
      for (std::size_t i = 0; i < n; ++i) {
        for (std::uint32_t p = new_start[i]; p < new_start[i + 1]; ++p) {
          const std::int32_t oa = old_row_of_id[s_id[i]];
          const std::int32_t ob = old_row_of_id[s_id[new_j[p]]];
          if (oa < 0 || ob < 0) continue;
          const auto owner = static_cast<std::uint32_t>(std::min(oa, ob));
          const auto other = static_cast<std::uint32_t>(std::max(oa, ob));
          for (std::uint32_t q = ss_start[owner]; q < ss_start[owner + 1]; ++q) {
            if (ss_j[q] == other) {
              if (ss_active[q]) {
                // The stored history belongs to the old (owner, other) orientation.
                const double sign = (oa == static_cast<std::int32_t>(owner)) ? 1.0 : -1.0;
                new_shear[p] = sign * ss_shear[q];
                if (rolling) new_rolling[p] = sign * ss_rolling[q];
                new_active[p] = 1;
              }
              break;
            }
          }
        }
      }
    }
    ss_start.swap(new_start);
    ss_j.swap(new_j);
    ss_shear.swap(new_shear);
    ss_rolling.swap(new_rolling);
    ss_active.swap(new_active);
    ss_force.resize(ss_j.size());
  }

  void transfer_segment_history(std::vector<std::uint32_t>& sg_start_new, std::vector<std::uint32_t>& sg_seg_new) {
    // Old active pairs, keyed by stable ids, sorted; new pairs look theirs up.
    struct Entry {
      std::uint64_t a, b;
      Vec3 shear;
      bool operator<(const Entry& o) const { return a < o.a || (a == o.a && b < o.b); }
    };
    std::vector<Entry> old;
    if (sg_start.size() == list_sphere_id.size() + 1) {
      for (std::size_t r = 0; r + 1 < sg_start.size(); ++r) {
        for (std::uint32_t p = sg_start[r]; p < sg_start[r + 1]; ++p) {
          if (sg_active[p]) old.push_back({list_sphere_id[r], list_seg_key[sg_seg[p]], sg_shear[p]});
        }
      }
    }
    std::sort(old.begin(), old.end());
    // The history the old active pair with stable key (a, b) left, if there was one.
    auto find_old = [&old](std::uint64_t a, std::uint64_t b) -> const Entry* {
      const auto it = std::lower_bound(old.begin(), old.end(), Entry{a, b, Vec3::Zero()});
      return it != old.end() && it->a == a && it->b == b ? &*it : nullptr;
    };
    const std::size_t np = sg_seg_new.size();
    std::vector<Vec3> shear(np, Vec3::Zero());
    std::vector<std::uint8_t> active(np, 0);
    for (std::size_t i = 0; i + 1 < sg_start_new.size(); ++i) {
      for (std::uint32_t p = sg_start_new[i]; p < sg_start_new[i + 1]; ++p) {
        if (const Entry* e = find_old(s_id[i], seg_key[sg_seg_new[p]])) {
          shear[p] = e->shear;
          active[p] = 1;
        }
      }
    }
    sg_start.swap(sg_start_new);
    sg_seg.swap(sg_seg_new);
    sg_shear.swap(shear);
    sg_active.swap(active);
    sg_force.resize(sg_seg.size());

    old.clear();
    for (std::size_t p = 0; p < gg_a.size(); ++p) {
      if (gg_active[p]) old.push_back({list_seg_key[gg_a[p]], list_seg_key[gg_b[p]], gg_shear[p]});
    }
    std::sort(old.begin(), old.end());
    const std::size_t nq = new_a.size();
    std::vector<Vec3> gshear(nq, Vec3::Zero());
    std::vector<std::uint8_t> gactive(nq, 0);
    for (std::size_t p = 0; p < nq; ++p) {
      if (const Entry* e = find_old(seg_key[new_a[p]], seg_key[new_b[p]])) {
        gshear[p] = e->shear;
        gactive[p] = 1;
      }
    }
    gg_a.swap(new_a);
    gg_b.swap(new_b);
    gg_shear.swap(gshear);
    gg_active.swap(gactive);
    gg_force.resize(gg_a.size());
  }

  static void counting_index(const std::vector<std::uint32_t>& owner, std::size_t n, std::vector<std::uint32_t>& start,
                             std::vector<std::uint32_t>& index) {
    start.assign(n + 1, 0);
    for (std::uint32_t o : owner) ++start[o + 1];
    for (std::size_t k = 1; k <= n; ++k) start[k] += start[k - 1];
    index.resize(owner.size());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t p = 0; p < owner.size(); ++p) index[fill[owner[p]]++] = static_cast<std::uint32_t>(p);
  }

  void build_reverse_indices() {
    counting_index(ss_j, sx.size(), ss_rev_start, ss_rev);
    counting_index(sg_seg, segment_count(), sg_rev_start, sg_rev);
    // Segment–segment: each pair appears under both segments; entry = 2·pair + side.
    const std::size_t ns = segment_count();
    gg_rev_start.assign(ns + 1, 0);
    for (std::size_t p = 0; p < gg_a.size(); ++p) {
      ++gg_rev_start[gg_a[p] + 1];
      ++gg_rev_start[gg_b[p] + 1];
    }
    for (std::size_t k = 1; k <= ns; ++k) gg_rev_start[k] += gg_rev_start[k - 1];
    gg_rev.resize(2 * gg_a.size());
    std::vector<std::uint32_t> fill(gg_rev_start.begin(), gg_rev_start.end() - 1);
    for (std::size_t p = 0; p < gg_a.size(); ++p) {
      gg_rev[fill[gg_a[p]]++] = static_cast<std::uint32_t>(2 * p);
      gg_rev[fill[gg_b[p]]++] = static_cast<std::uint32_t>(2 * p + 1);
    }
  }

  // ---------------------------------------------------------------- forces
  // history_dt: the step the tangential springs advance by (0 when forces are only refreshed,
  // e.g. at construction or after adding bodies).
  void compute_forces(double t_force, double history_dt) {
    const Vec3 g = g_effective(t_force);
    const std::size_t n = sx.size();
    const std::size_t ns = segment_count();
    const std::size_t nstraws = straws.size();
    const auto ni = static_cast<std::ptrdiff_t>(n);
    const auto nsi = static_cast<std::ptrdiff_t>(ns);
    const auto nki = static_cast<std::ptrdiff_t>(nstraws);
    const ContactLaw& lw = law;
    const double drag = background_damping;

    const Vec3* const q_x = sx.data();
    const Vec3* const q_v = sv.data();
    const Vec3* const q_w = sw.data();
    const double* const q_radius = s_radius.data();
    const double* const q_mass = s_mass.data();
    const Material* const q_material = s_material.data();
    const std::uint32_t* const q_start = ss_start.data();
    const std::uint32_t* const q_j = ss_j.data();
    std::uint8_t* const q_active = ss_active.data();
    Vec3* const q_shear = ss_shear.data();
    Vec3* const q_rolling = ss_rolling.data();
    SpherePairForce* const q_force = ss_force.data();
    const std::uint32_t* const q_rev_start = ss_rev_start.data();
    const std::uint32_t* const q_rev = ss_rev.data();
    const bool per = periodic;
    const bool roll = rolling;
    const double lx = length_x;
    const double ly = length_y;

#pragma omp parallel num_threads(threads)
    {
      ObstacleContacts oc;  // per thread, reused for every body
      // 1. sphere–sphere pairs, by rows (static schedule: each pair always computed alike).
      //    Raw pointers in locals: the compiler need not reload them after every store.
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
          Vec3 d = xi - q_x[j];
          if (per) {
            d.x() -= lx * std::nearbyint(d.x() / lx);
            d.y() -= ly * std::nearbyint(d.y() / ly);
          }
          const double rj = q_radius[j];
          const double sum = ri + rj;
          const double dist2 = d.squaredNorm();
          if (dist2 >= sum * sum) {
            if (q_active[p]) {
              q_active[p] = 0;
              q_shear[p].setZero();
              if (roll) q_rolling[p].setZero();
            }
            continue;
          }
          q_active[p] = 1;
          const double dist = std::sqrt(dist2);
          ContactGeometry geo;
          geo.normal = d * (1.0 / dist);
          geo.overlap = sum - dist;
          const double ai = ri - 0.5 * geo.overlap;
          const double aj = rj - 0.5 * geo.overlap;
          const Vec3 vrel = vi - q_v[j] - (ai * wi + aj * q_w[j]).cross(geo.normal);
          const double mj = q_mass[j];
          // m*, R* and a_j/a_i from one division.
          const double msum = mi + mj;
          const double inv = 1.0 / (msum * sum * ai);
          const double m_eff = mi * mj * sum * ai * inv;
          const double r_eff = ri * rj * msum * ai * inv;
          const double lever_ratio = aj * msum * sum * inv;
          const PairCoefficients& pc = lw.pair(mat_i, q_material[j]);
          const ContactForce cf = contact_force(lw, pc, geo, vrel, m_eff, r_eff, q_shear[p], history_dt);
          // Torques: the force acts at x_i − a_i n on i and (reaction) at x_j + a_j n on j.
          SpherePairForce& out = q_force[p];
          out.force = cf.force;
          out.torque_i = -ai * geo.normal.cross(cf.force);
          out.lever_ratio = lever_ratio;
          if (roll && pc.rolling_friction > 0.0) {
            rolling_torque(pc, cf, geo.normal, wi - q_w[j], r_eff, q_rolling[p], history_dt);
            out.torque_i += q_rolling[p];
          }
        }
      }

      // 2. sphere–segment pairs, by sphere rows.
      if (ns > 0) {
#pragma omp for schedule(static) nowait
        for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
          const auto i = static_cast<std::size_t>(ii);
          for (std::uint32_t p = sg_start[i]; p < sg_start[i + 1]; ++p) {
            const std::uint32_t seg = sg_seg[p];
            const std::uint32_t a = seg_node[seg];
            const Vec3 mid = 0.5 * (nx[a] + nx[a + 1]);
            const Vec3 shift = minimum_image(sx[i] - mid) - (sx[i] - mid);
            const Vec3 p0 = nx[a] - shift;
            const Vec3 p1 = nx[a + 1] - shift;
            auto geo = sphere_segment_contact(sx[i], s_radius[i], p0, p1, straws[seg_straw[seg]].radius_m);
            if (geo && geo->t_b >= 1.0 && !seg_last[seg]) geo.reset();  // joint ownership
            if (!geo) {
              if (sg_active[p]) {
                sg_active[p] = 0;
                sg_shear[p].setZero();
              }
              continue;
            }
            sg_active[p] = 1;
            const double t = geo->t_b;
            const Vec3 lever = geo->point - sx[i];
            const Vec3 v_sphere = sv[i] + sw[i].cross(lever);
            const Vec3 v_seg = (1.0 - t) * nv[a] + t * nv[a + 1];
            const double m_seg = segment_point_mass(seg, t);
            const double m_eff = s_mass[i] * m_seg / (s_mass[i] + m_seg);
            const double R = straws[seg_straw[seg]].radius_m;
            const double r_eff = s_radius[i] * R / (s_radius[i] + R);
            const PairCoefficients& pc = lw.pair(s_material[i], Material::straw);
            const ContactForce cf = contact_force(lw, pc, *geo, v_sphere - v_seg, m_eff, r_eff, sg_shear[p], history_dt);
            sg_force[p] = {cf.force, lever.cross(cf.force), t};
          }
        }

        // 3. segment–segment pairs.
        const auto nq = static_cast<std::ptrdiff_t>(gg_a.size());
#pragma omp for schedule(static) nowait
        for (std::ptrdiff_t pp = 0; pp < nq; ++pp) {
          const auto p = static_cast<std::size_t>(pp);
          const std::uint32_t sa = gg_a[p], sb = gg_b[p];
          const std::uint32_t a = seg_node[sa], b = seg_node[sb];
          const Vec3 ma = 0.5 * (nx[a] + nx[a + 1]);
          const Vec3 mb = 0.5 * (nx[b] + nx[b + 1]);
          const Vec3 shift = minimum_image(ma - mb) - (ma - mb);
          const double Ra = straws[seg_straw[sa]].radius_m;
          const double Rb = straws[seg_straw[sb]].radius_m;
          auto geo = segment_segment_contact(nx[a], nx[a + 1], Ra, nx[b] - shift, nx[b + 1] - shift, Rb);
          if (geo && ((geo->t_a >= 1.0 && !seg_last[sa]) || (geo->t_b >= 1.0 && !seg_last[sb]))) geo.reset();
          if (!geo) {
            if (gg_active[p]) {
              gg_active[p] = 0;
              gg_shear[p].setZero();
            }
            continue;
          }
          gg_active[p] = 1;
          const double ta = geo->t_a, tb = geo->t_b;
          const Vec3 va = (1.0 - ta) * nv[a] + ta * nv[a + 1];
          const Vec3 vb = (1.0 - tb) * nv[b] + tb * nv[b + 1];
          const double m1 = segment_point_mass(sa, ta);
          const double m2 = segment_point_mass(sb, tb);
          const PairCoefficients& pc = lw.pair(Material::straw, Material::straw);
          const ContactForce cf =
              contact_force(lw, pc, *geo, va - vb, m1 * m2 / (m1 + m2), Ra * Rb / (Ra + Rb), gg_shear[p], history_dt);
          gg_force[p] = {cf.force, ta, tb};
        }
      }

      // Stages 1–3 fill disjoint buffers (nowait); the gathers below read all of them.
#pragma omp barrier
      // 4. spheres: body forces, walls and bars, and the gather of their pairs in list order.
      //    (nowait: stages 5–6 touch only straw data.)
#pragma omp for schedule(static) nowait
      for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        const double mi = s_mass[i];
        Vec3 f = mi * g + s_ext[i] - (drag * mi) * sv[i];
        Vec3 tq = Vec3::Zero();
        const int noc = sphere_obstacles(sx[i], s_radius[i], oc);
        unsigned used = 0;
        SphereSlots& slots = s_slots[i];
        for (int c = 0; c < noc; ++c) {
          const ContactGeometry& geo = oc[static_cast<std::size_t>(c)].geometry;
          bool fresh = false;
          const int k = claim_slot(slots, oc[static_cast<std::size_t>(c)].key, used, fresh);
          Vec3 scratch_shear = Vec3::Zero();
          Vec3 scratch_rolling = Vec3::Zero();
          Vec3& shear = k >= 0 ? slots[static_cast<std::size_t>(k)].shear : scratch_shear;
          const Vec3 lever = geo.point - sx[i];
          const Vec3 vrel = sv[i] + sw[i].cross(lever);
          const PairCoefficients& pc = lw.pair(s_material[i], Material::steel);
          const ContactForce cf = contact_force(lw, pc, geo, vrel, mi, s_radius[i], shear, history_dt);
          f += cf.force;
          tq += lever.cross(cf.force);
          if (rolling && pc.rolling_friction > 0.0) {
            Vec3& m_r = k >= 0 ? s_slot_rolling[i][static_cast<std::size_t>(k)] : scratch_rolling;
            if (fresh) m_r.setZero();
            rolling_torque(pc, cf, geo.normal, sw[i], s_radius[i], m_r, history_dt);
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
          for (std::uint32_t p = sg_start[i]; p < sg_start[i + 1]; ++p) {
            if (sg_active[p]) {
              f += sg_force[p].force;
              tq += sg_force[p].torque;
            }
          }
        }
        sf[i] = f;
        st[i] = tq;
      }

      if (ns > 0) {
        // 5. segments: walls and bars, and the gather of their pairs, as forces on the two nodes.
#pragma omp for schedule(static)
        for (std::ptrdiff_t gg = 0; gg < nsi; ++gg) {
          const auto seg = static_cast<std::uint32_t>(gg);
          const std::uint32_t a = seg_node[seg];
          Vec3 fa = Vec3::Zero();
          Vec3 fb = Vec3::Zero();
          const int noc = segment_obstacles(seg, oc);
          unsigned used = 0;
          SegmentSlots& slots = seg_slots[seg];
          const double R = straws[seg_straw[seg]].radius_m;
          for (int c = 0; c < noc; ++c) {
            const ContactGeometry& geo = oc[static_cast<std::size_t>(c)].geometry;
            bool fresh = false;
            const int k = claim_slot(slots, oc[static_cast<std::size_t>(c)].key, used, fresh);
            ObstacleSlot scratch;
            ObstacleSlot& h = k >= 0 ? slots[static_cast<std::size_t>(k)] : scratch;
            const double t = geo.t_a;
            const Vec3 vrel = (1.0 - t) * nv[a] + t * nv[a + 1];
            const PairCoefficients& pc = lw.pair(Material::straw, Material::steel);
            const ContactForce cf = contact_force(lw, pc, geo, vrel, segment_point_mass(seg, t), R, h.shear, history_dt);
            fa += (1.0 - t) * cf.force;
            fb += t * cf.force;
          }
          release_unused_slots(slots, used);
          for (std::uint32_t k = sg_rev_start[seg]; k < sg_rev_start[seg + 1]; ++k) {
            const std::uint32_t p = sg_rev[k];
            if (sg_active[p]) {
              const double t = sg_force[p].t;
              fa -= (1.0 - t) * sg_force[p].force;
              fb -= t * sg_force[p].force;
            }
          }
          for (std::uint32_t k = gg_rev_start[seg]; k < gg_rev_start[seg + 1]; ++k) {
            const std::uint32_t e = gg_rev[k];
            const std::uint32_t p = e >> 1;
            if (!gg_active[p]) continue;
            const SegmentPairForce& pf = gg_force[p];
            if (e & 1u) {
              fa -= (1.0 - pf.t_b) * pf.force;
              fb -= pf.t_b * pf.force;
            } else {
              fa += (1.0 - pf.t_a) * pf.force;
              fb += pf.t_a * pf.force;
            }
          }
          seg_fa[seg] = fa;
          seg_fb[seg] = fb;
        }

        // 6. straws: node forces = gravity + external + contacts + internal springs.
#pragma omp for schedule(static)
        for (std::ptrdiff_t kk = 0; kk < nki; ++kk) {
          const StrawModel& m = straws[static_cast<std::size_t>(kk)];
          const std::uint32_t first = m.first_node;
          const std::uint32_t seg0 = first - static_cast<std::uint32_t>(kk);  // straws' segments are contiguous
          for (std::uint32_t j = 0; j < m.node_count; ++j) {
            const std::uint32_t node = first + j;
            Vec3 f = n_mass[node] * g + n_ext[node] - (drag * n_mass[node]) * nv[node];
            if (j > 0) f += seg_fb[seg0 + j - 1];
            if (j + 1 < m.node_count) f += seg_fa[seg0 + j];
            nf[node] = f;
          }
          add_straw_internal_forces(m, &nx[first], &nv[first], &nf[first]);
        }
      }
    }
  }

  // ---------------------------------------------------------------- integration
  // First half kick and drift. Returns the largest squared displacement since the last list
  // build; `ok` = false when some body's half-step velocity is not finite or moves it further
  // than the smallest body radius in this step.
  double kick_drift(double dt_step, bool& ok) {
    const double h = 0.5 * dt_step;
    const std::size_t n = sx.size();
    const std::size_t nn = nx.size();
    double max_d2 = 0.0;
    const auto ni = static_cast<std::ptrdiff_t>(n);
    const auto nni = static_cast<std::ptrdiff_t>(nn);
    const double limit = min_radius / dt_step;
    const double limit2 = limit * limit;
    int bad = 0;
#pragma omp parallel num_threads(threads) reduction(max : max_d2) reduction(| : bad)
    {
#pragma omp for schedule(static)
      for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        sv[i] += (h * s_inv_mass[i]) * sf[i];
        sw[i] += (h * s_inv_inertia[i]) * st[i];
        bad |= !(sv[i].squaredNorm() <= limit2);
        sx[i] += dt_step * sv[i];
        if (periodic) wrap(sx[i]);
        const double d2 = minimum_image(sx[i] - s_build[i]).squaredNorm();
        max_d2 = std::max(max_d2, d2);
      }
#pragma omp for schedule(static)
      for (std::ptrdiff_t jj = 0; jj < nni; ++jj) {
        const auto j = static_cast<std::size_t>(jj);
        if (n_fixed[j]) continue;
        nv[j] += (h * n_inv_mass[j]) * nf[j];
        bad |= !(nv[j].squaredNorm() <= limit2);
        nx[j] += dt_step * nv[j];
        max_d2 = std::max(max_d2, (nx[j] - n_build[j]).squaredNorm());
      }
    }
    ok = bad == 0;
    return max_d2;
  }

  // Second half kick. Returns false when some body's new velocity is not finite or would carry
  // it further than the smallest body radius in one step (check_state() says which).
  [[nodiscard]] bool kick(double dt_step) {
    const double h = 0.5 * dt_step;
    const auto ni = static_cast<std::ptrdiff_t>(sx.size());
    const auto nni = static_cast<std::ptrdiff_t>(nx.size());
    const double limit = min_radius / dt_step;
    const double limit2 = limit * limit;
    int bad = 0;
#pragma omp parallel num_threads(threads) reduction(| : bad)
    {
#pragma omp for schedule(static) nowait
      for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        sv[i] += (h * s_inv_mass[i]) * sf[i];
        sw[i] += (h * s_inv_inertia[i]) * st[i];
        const double r = s_radius[i];
        bad |= !(sv[i].squaredNorm() <= limit2 && (r * r) * sw[i].squaredNorm() <= limit2);
      }
#pragma omp for schedule(static)
      for (std::ptrdiff_t jj = 0; jj < nni; ++jj) {
        const auto j = static_cast<std::size_t>(jj);
        if (!n_fixed[j]) nv[j] += (h * n_inv_mass[j]) * nf[j];
        bad |= !(nv[j].squaredNorm() <= limit2);
      }
    }
    return bad == 0;
  }

  // Throws std::runtime_error naming the first body whose state is not finite or whose speed
  // carries it further than the smallest body radius per step (a blow-up: the time step is too
  // large for some contact or spring). Called when kick() reported a problem.
  [[noreturn]] void fail_unstable(double dt_step) const {
    const double limit = min_radius / dt_step;
    // Appends only (GCC 12 warns falsely about chains of std::string operator+).
    std::string what;
    auto add_vec = [&what](const Vec3& v) {
      what += '(';
      what += detail::number_text(v.x());
      what += ", ";
      what += detail::number_text(v.y());
      what += ", ";
      what += detail::number_text(v.z());
      what += ')';
    };
    bool found = false;
    for (std::size_t i = 0; i < sx.size() && !found; ++i) {
      const bool finite = sx[i].allFinite() && sv[i].allFinite() && sw[i].allFinite();
      if (!finite || !(sv[i].norm() <= limit && s_radius[i] * sw[i].norm() <= limit)) {
        found = true;
        what += "sphere id ";
        what += std::to_string(s_id[i]);
        what += " at ";
        add_vec(sx[i]);
        what += " with velocity ";
        add_vec(sv[i]);
        what += " m/s, angular velocity ";
        add_vec(sw[i]);
        what += " rad/s";
      }
    }
    for (std::size_t k = 0; k < straws.size() && !found; ++k) {
      const StrawModel& m = straws[k];
      for (std::uint32_t j = 0; j < m.node_count && !found; ++j) {
        const std::uint32_t node = m.first_node + j;
        if (!(nx[node].allFinite() && nv[node].allFinite() && nv[node].norm() <= limit)) {
          found = true;
          what += "straw id ";
          what += std::to_string(straw_id[k]);
          what += " node ";
          what += std::to_string(j);
          what += " at ";
          add_vec(nx[node]);
          what += " with velocity ";
          add_vec(nv[node]);
          what += " m/s";
        }
      }
    }
    std::string message = "winnow engine: numerical blow-up at step ";
    message += std::to_string(steps + 1);
    message += " (t = ";
    message += detail::number_text(time + dt_step);
    message += " s, dt = ";
    message += detail::number_text(dt_step);
    message += " s): ";
    message += what;
    message += " is not finite or moves more than ";
    message += detail::number_text(min_radius);
    message += " m (the smallest body radius) in one step; the time step is too large for some contact or spring";
    throw std::runtime_error(message);
  }

  // Removes and reports bodies below the grating.
  void remove_passed(Observer* observer) {
    const double depth = config.pass_depth_m;
    std::size_t kept = 0;
    bool removed_any = false;
    for (std::size_t i = 0; i < sx.size(); ++i) {
      if (sx[i].z() < -(s_radius[i] + depth)) {
        if (observer) observer->on_passed(PassedBody{time, BodyKind::sphere, s_id[i], s_mass[i]});
        removed_any = true;
        continue;
      }
      if (kept != i) {
        sx[kept] = sx[i];
        sv[kept] = sv[i];
        sw[kept] = sw[i];
        sf[kept] = sf[i];
        st[kept] = st[i];
        s_ext[kept] = s_ext[i];
        s_build[kept] = s_build[i];
        s_radius[kept] = s_radius[i];
        s_mass[kept] = s_mass[i];
        s_inv_mass[kept] = s_inv_mass[i];
        s_inv_inertia[kept] = s_inv_inertia[i];
        s_id[kept] = s_id[i];
        s_material[kept] = s_material[i];
        s_slots[kept] = s_slots[i];
        if (rolling) s_slot_rolling[kept] = s_slot_rolling[i];
      }
      ++kept;
    }
    if (removed_any) {
      auto shrink = [kept](auto& v) { v.resize(kept); };
      shrink(sx), shrink(sv), shrink(sw), shrink(sf), shrink(st), shrink(s_ext), shrink(s_build);
      shrink(s_radius), shrink(s_mass), shrink(s_inv_mass), shrink(s_inv_inertia), shrink(s_id);
      shrink(s_material), shrink(s_slots);
      if (rolling) shrink(s_slot_rolling);
      need_rebuild = true;
    }
    // Straws: every node below −pass_depth.
    bool straw_removed = false;
    for (std::size_t k = 0; k < straws.size(); ++k) {
      const StrawModel& m = straws[k];
      bool below = true;
      for (std::uint32_t j = 0; j < m.node_count && below; ++j) below = nx[m.first_node + j].z() < -depth;
      if (below) {
        straw_removed = true;
        if (observer) observer->on_passed(PassedBody{time, BodyKind::straw, straw_id[k], straw_mass[k]});
        straws[k].node_count = 0;  // mark
      }
    }
    if (straw_removed) compact_straws();
    // Keep the lists consistent with the storage (potential_energy, neighbour_pairs read them).
    if (need_rebuild) rebuild();
  }

  void compact_straws() {
    std::vector<StrawModel> ks;
    std::vector<std::uint32_t> ids;
    std::vector<double> masses;
    std::uint32_t write = 0;
    for (std::size_t k = 0; k < straws.size(); ++k) {
      StrawModel m = straws[k];
      if (m.node_count == 0) continue;
      for (std::uint32_t j = 0; j < m.node_count; ++j) {
        const std::uint32_t from = m.first_node + j;
        const std::uint32_t to = write + j;
        nx[to] = nx[from];
        nv[to] = nv[from];
        nf[to] = nf[from];
        n_ext[to] = n_ext[from];
        n_build[to] = n_build[from];
        n_mass[to] = n_mass[from];
        n_inv_mass[to] = n_inv_mass[from];
        n_fixed[to] = n_fixed[from];
      }
      m.first_node = write;
      write += m.node_count;
      ks.push_back(m);
      ids.push_back(straw_id[k]);
      masses.push_back(straw_mass[k]);
    }
    for (auto* v : {&nx, &nv, &nf, &n_ext, &n_build}) v->resize(write);
    n_mass.resize(write);
    n_inv_mass.resize(write);
    n_fixed.resize(write);
    straws.swap(ks);
    straw_id.swap(ids);
    straw_mass.swap(masses);
    index_segments();
  }

  double kinetic_energy() const {
    const double vb = box.velocity_m_per_s(time);
    const Vec3 vbox(0.0, 0.0, vb);
    double e = 0.0;
    for (std::size_t i = 0; i < sx.size(); ++i) {
      e += 0.5 * s_mass[i] * (sv[i] + vbox).squaredNorm() + 0.5 / s_inv_inertia[i] * sw[i].squaredNorm();
    }
    for (std::size_t j = 0; j < nx.size(); ++j) e += 0.5 * n_mass[j] * (nv[j] + vbox).squaredNorm();
    return e;
  }

  double normal_energy(const PairCoefficients& pc, double overlap, double r_eff) const {
    if (law.model == NormalModel::hertz) {
      return 0.4 * (4.0 / 3.0) * pc.effective_modulus_pa * std::sqrt(r_eff) * std::pow(overlap, 2.5);
    }
    return 0.5 * law.linear_normal_stiffness_n_per_m * overlap * overlap;
  }

  double potential_energy() const {
    const Vec3& g = config.gravity_m_per_s2;
    double e = 0.0;
    for (std::size_t i = 0; i < sx.size(); ++i) {
      e -= s_mass[i] * g.dot(sx[i]);
      ObstacleContacts oc;
      const int noc = sphere_obstacles(sx[i], s_radius[i], oc);
      for (int c = 0; c < noc; ++c) {
        e += normal_energy(law.pair(s_material[i], Material::steel), oc[static_cast<std::size_t>(c)].geometry.overlap,
                           s_radius[i]);
      }
      for (std::uint32_t p = ss_start[i]; p < ss_start[i + 1]; ++p) {
        const std::uint32_t j = ss_j[p];
        const double dist = minimum_image(sx[i] - sx[j]).norm();
        const double overlap = s_radius[i] + s_radius[j] - dist;
        if (overlap > 0.0) {
          e += normal_energy(law.pair(s_material[i], s_material[j]), overlap,
                             s_radius[i] * s_radius[j] / (s_radius[i] + s_radius[j]));
        }
      }
      for (std::uint32_t p = sg_start.empty() ? 0 : sg_start[i]; !sg_start.empty() && p < sg_start[i + 1]; ++p) {
        const std::uint32_t seg = sg_seg[p];
        const std::uint32_t a = seg_node[seg];
        const Vec3 mid = 0.5 * (nx[a] + nx[a + 1]);
        const Vec3 shift = minimum_image(sx[i] - mid) - (sx[i] - mid);
        const double R = straws[seg_straw[seg]].radius_m;
        auto geo = sphere_segment_contact(sx[i], s_radius[i], nx[a] - shift, nx[a + 1] - shift, R);
        if (geo && !(geo->t_b >= 1.0 && !seg_last[seg])) {
          e += normal_energy(law.pair(s_material[i], Material::straw), geo->overlap, s_radius[i] * R / (s_radius[i] + R));
        }
      }
    }
    for (std::size_t j = 0; j < nx.size(); ++j) e -= n_mass[j] * g.dot(nx[j]);
    for (const StrawModel& m : straws) e += straw_internal_energy_j(m, &nx[m.first_node]);
    for (std::uint32_t seg = 0; seg < segment_count(); ++seg) {
      ObstacleContacts oc;
      const int noc = segment_obstacles(seg, oc);
      const double R = straws[seg_straw[seg]].radius_m;
      for (int c = 0; c < noc; ++c) {
        e += normal_energy(law.pair(Material::straw, Material::steel), oc[static_cast<std::size_t>(c)].geometry.overlap, R);
      }
    }
    for (std::size_t p = 0; p < gg_a.size(); ++p) {
      const std::uint32_t sa = gg_a[p], sb = gg_b[p];
      const std::uint32_t a = seg_node[sa], b = seg_node[sb];
      const Vec3 ma = 0.5 * (nx[a] + nx[a + 1]);
      const Vec3 mb = 0.5 * (nx[b] + nx[b + 1]);
      const Vec3 shift = minimum_image(ma - mb) - (ma - mb);
      const double Ra = straws[seg_straw[sa]].radius_m;
      const double Rb = straws[seg_straw[sb]].radius_m;
      auto geo = segment_segment_contact(nx[a], nx[a + 1], Ra, nx[b] - shift, nx[b + 1] - shift, Rb);
      if (geo && !((geo->t_a >= 1.0 && !seg_last[sa]) || (geo->t_b >= 1.0 && !seg_last[sb]))) {
        e += normal_energy(law.pair(Material::straw, Material::straw), geo->overlap, Ra * Rb / (Ra + Rb));
      }
    }
    return e;
  }

  std::size_t memory() const {
    std::size_t b = 0;
    b += bytes_of(sx) + bytes_of(sv) + bytes_of(sw) + bytes_of(sf) + bytes_of(st) + bytes_of(s_ext) + bytes_of(s_build);
    b += bytes_of(s_radius) + bytes_of(s_mass) + bytes_of(s_inv_mass) + bytes_of(s_inv_inertia) + bytes_of(s_id);
    b += bytes_of(s_material) + bytes_of(s_slots) + bytes_of(s_slot_rolling) + bytes_of(s_cell);
    b += bytes_of(straws) + bytes_of(straw_id) + bytes_of(straw_mass);
    b += bytes_of(nx) + bytes_of(nv) + bytes_of(nf) + bytes_of(n_ext) + bytes_of(n_build) + bytes_of(n_mass);
    b += bytes_of(n_inv_mass) + bytes_of(n_fixed);
    b += bytes_of(seg_node) + bytes_of(seg_straw) + bytes_of(seg_local) + bytes_of(seg_last) + bytes_of(seg_key);
    b += bytes_of(seg_slots) + bytes_of(seg_fa) + bytes_of(seg_fb) + bytes_of(seg_mid) + bytes_of(list_slot_key);
    b += sphere_grid.memory_bytes() + segment_grid.memory_bytes();
    b += bytes_of(ss_start) + bytes_of(ss_j) + bytes_of(ss_rev_start) + bytes_of(ss_rev) + bytes_of(ss_shear);
    b += bytes_of(ss_rolling) + bytes_of(ss_active) + bytes_of(ss_force) + bytes_of(list_sphere_id);
    b += bytes_of(sg_start) + bytes_of(sg_seg) + bytes_of(sg_rev_start) + bytes_of(sg_rev) + bytes_of(sg_shear);
    b += bytes_of(sg_active) + bytes_of(sg_force);
    b += bytes_of(gg_a) + bytes_of(gg_b) + bytes_of(gg_rev_start) + bytes_of(gg_rev) + bytes_of(gg_shear);
    b += bytes_of(gg_active) + bytes_of(gg_force) + bytes_of(list_seg_key);
    b += bytes_of(new_start) + bytes_of(new_j) + bytes_of(new_a) + bytes_of(new_b) + bytes_of(new_shear);
    b += bytes_of(new_rolling) + bytes_of(new_active) + bytes_of(old_row_of_id);
    return b;
  }
};

// -------------------------------------------------------------------- Simulation

Simulation::Simulation(SimulationConfig config) : m_state(std::make_unique<State>()) {
  std::vector<ConfigError> errors = validate(config);
  if (!errors.empty()) throw InvalidConfig(std::move(errors));
  State& s = *m_state;
  s.config = std::move(config);
  s.law = ContactLaw::from_settings(s.config.contact);
  for (const auto& row : s.config.contact.pairs) {
    for (const PairProperties& p : row) s.rolling = s.rolling || p.rolling_friction > 0.0;
  }
  s.box = Box(s.config.box);
  s.dt = s.config.integration.dt_s;
  s.threads = s.config.integration.threads;
  s.skin = s.config.integration.neighbour_skin_m;
  s.periodic = s.config.box.lateral == LateralBoundary::periodic;
  s.length_x = s.config.box.length_x_m;
  s.length_y = s.config.box.length_y_m;
  for (const SphereSpec& sp : s.config.spheres) s.add_sphere(sp);
  for (const StrawSpec& st : s.config.straws) s.add_straw(st);
  s.rebuild();
  s.compute_forces(0.0, 0.0);
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step(double dt_s, Observer* observer) {
  State& s = *m_state;
  // First half: v += a dt/2, x += v dt.
  bool ok = true;
  const double max_d2 = s.kick_drift(dt_s, ok);
  if (!ok) s.fail_unstable(dt_s);
  const double t_new = s.time + dt_s;
  // (The box moves with time; in the box frame only its acceleration, used below, matters.)
  const double half_skin = 0.5 * s.skin;
  if (s.need_rebuild || max_d2 > half_skin * half_skin) s.rebuild();
  s.compute_forces(t_new, dt_s);
  if (!s.kick(dt_s)) s.fail_unstable(dt_s);
  s.time = t_new;
  ++s.steps;
  s.remove_passed(observer);
  if (observer) {
    const std::uint64_t every = observer->step_interval();
    if (every > 0 && s.steps % every == 0) {
      StepInfo info;
      info.step = s.steps;
      info.time_s = s.time;
      info.box_z_m = s.box.z_m(s.time);
      info.kinetic_energy_j = observer->wants_kinetic_energy() ? s.kinetic_energy() : 0.0;
      info.sphere_count = s.sx.size();
      info.straw_count = s.straws.size();
      observer->on_step(info);
    }
  }
}

std::uint64_t Simulation::run(std::uint64_t steps, Observer& observer, std::stop_token stop) {
  std::uint64_t done = 0;
  while (done < steps) {
    if (stop.stop_requested()) break;
    step(m_state->dt, &observer);
    ++done;
  }
  return done;
}

namespace {

// Validates new bodies like the initial ones (each against the current time step), then adds them.
template <class Spec, class Validate, class CriticalStepOf, class Add>
std::vector<std::uint32_t> add_bodies(const SimulationConfig& config, double dt, std::span<const Spec> bodies,
                                      const char* kind, Validate validate, CriticalStepOf critical_step_of, Add add) {
  std::vector<ConfigError> errors;
  detail::CriticalStep worst{std::numeric_limits<double>::infinity(), ""};
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    validate(config, bodies[i], std::string(kind) + "[" + std::to_string(i) + "]", errors);
    const auto cs = critical_step_of(config, bodies[i]);
    if (cs.dt_s < worst.dt_s) worst = cs;
  }
  SimulationConfig check = config;
  check.integration.dt_s = dt;
  detail::check_time_step(check, worst, errors);
  if (!errors.empty()) throw InvalidConfig(std::move(errors));
  std::vector<std::uint32_t> ids;
  for (const Spec& body : bodies) ids.push_back(add(body));
  return ids;
}

}  // namespace

std::vector<std::uint32_t> Simulation::add_spheres(std::span<const SphereSpec> spheres) {
  State& s = *m_state;
  auto ids = add_bodies(s.config, s.dt, spheres, "spheres", detail::validate_sphere, detail::critical_step_of_sphere,
                        [&s](const SphereSpec& sp) {
                          const auto id = s.next_sphere_id;
                          s.add_sphere(sp);
                          return id;
                        });
  s.rebuild();
  s.compute_forces(s.time, 0.0);
  return ids;
}

std::vector<std::uint32_t> Simulation::add_straws(std::span<const StrawSpec> straws) {
  State& s = *m_state;
  auto ids = add_bodies(s.config, s.dt, straws, "straws", detail::validate_straw, detail::critical_step_of_straw,
                        [&s](const StrawSpec& st) {
                          const auto id = s.next_straw_id;
                          s.add_straw(st);
                          return id;
                        });
  s.rebuild();
  s.compute_forces(s.time, 0.0);
  return ids;
}

void Simulation::set_oscillation(const OscillationSettings& oscillation) {
  State& s = *m_state;
  // The new motion changes the impact speeds the time step must survive (config.hpp).
  SimulationConfig check = s.config;
  check.box.oscillation = oscillation;
  check.integration.dt_s = s.dt;
  std::vector<ConfigError> errors;
  if (!(oscillation.amplitude_m >= 0.0) || !std::isfinite(oscillation.amplitude_m)) {
    errors.push_back({"box.oscillation.amplitude_m", detail::number_text(oscillation.amplitude_m), ">= 0"});
  }
  if (!(oscillation.frequency_hz >= 0.0) || !std::isfinite(oscillation.frequency_hz)) {
    errors.push_back({"box.oscillation.frequency_hz", detail::number_text(oscillation.frequency_hz), ">= 0"});
  }
  if (!std::isfinite(oscillation.phase_rad)) {
    errors.push_back({"box.oscillation.phase_rad", detail::number_text(oscillation.phase_rad), "finite"});
  }
  if (errors.empty()) {
    detail::CriticalStep worst{std::numeric_limits<double>::infinity(), ""};
    for (const StrawSpec& t : s.straw_templates) {
      const auto cs = detail::critical_step_of_straw(check, t);
      if (cs.dt_s < worst.dt_s) worst = cs;
    }
    detail::check_time_step(check, worst, errors);
  }
  if (!errors.empty()) throw InvalidConfig(std::move(errors));
  s.box.set_oscillation(oscillation, s.time);
  s.config.box.oscillation = oscillation;
}

double Simulation::time_s() const { return m_state->time; }
std::uint64_t Simulation::step_count() const { return m_state->steps; }
double Simulation::dt_s() const { return m_state->dt; }
double Simulation::box_z_m() const { return m_state->box.z_m(m_state->time); }
double Simulation::kinetic_energy_j() const { return m_state->kinetic_energy(); }
double Simulation::potential_energy_j() const { return m_state->potential_energy(); }
std::size_t Simulation::sphere_count() const { return m_state->sx.size(); }
std::size_t Simulation::straw_count() const { return m_state->straws.size(); }

double Simulation::highest_straw_point_m() const {
  const State& s = *m_state;
  double top = -std::numeric_limits<double>::infinity();
  for (const StrawModel& m : s.straws) {
    for (std::uint32_t j = 0; j < m.node_count; ++j) top = std::max(top, s.nx[m.first_node + j].z() + m.radius_m);
  }
  return top;
}

Snapshot Simulation::snapshot() const {
  const State& s = *m_state;
  Snapshot snap;
  snap.time_s = s.time;
  snap.box_z_m = s.box.z_m(s.time);
  const Vec3 lift(0.0, 0.0, snap.box_z_m);
  snap.sphere_ids = s.s_id;
  snap.sphere_positions.reserve(s.sx.size());
  for (const Vec3& x : s.sx) snap.sphere_positions.push_back(x + lift);
  snap.sphere_radii_m = s.s_radius;
  snap.straw_ids = s.straw_id;
  for (const StrawModel& m : s.straws) {
    std::vector<Vec3> nodes;
    nodes.reserve(m.node_count);
    for (std::uint32_t j = 0; j < m.node_count; ++j) nodes.push_back(s.nx[m.first_node + j] + lift);
    snap.straw_nodes.push_back(std::move(nodes));
  }
  return snap;
}

const SimulationConfig& Simulation::config() const { return m_state->config; }
std::span<const Vec3> Simulation::sphere_positions() const { return m_state->sx; }
std::span<const Vec3> Simulation::sphere_velocities() const { return m_state->sv; }
std::span<const Vec3> Simulation::sphere_angular_velocities() const { return m_state->sw; }
std::span<const Vec3> Simulation::straw_node_positions() const { return m_state->nx; }
std::span<const Vec3> Simulation::straw_node_velocities() const { return m_state->nv; }
std::span<const std::uint32_t> Simulation::sphere_ids() const { return m_state->s_id; }
std::size_t Simulation::straw_first_node(std::size_t straw) const { return m_state->straws.at(straw).first_node; }

void Simulation::set_node_external_force(std::size_t node, const Vec3& force_n) { m_state->n_ext.at(node) = force_n; }

void Simulation::set_node_fixed(std::size_t node, bool fixed) {
  State& s = *m_state;
  s.n_fixed.at(node) = fixed ? 1 : 0;
  if (fixed) s.nv[node].setZero();
}

void Simulation::set_sphere_external_force(std::size_t sphere, const Vec3& force_n) { m_state->s_ext.at(sphere) = force_n; }

void Simulation::set_sphere_velocity(std::size_t sphere, const Vec3& velocity_m_per_s,
                                     const Vec3& angular_velocity_rad_per_s) {
  m_state->sv.at(sphere) = velocity_m_per_s;
  m_state->sw.at(sphere) = angular_velocity_rad_per_s;
}

void Simulation::set_node_velocity(std::size_t node, const Vec3& velocity_m_per_s) {
  if (!m_state->n_fixed.at(node)) m_state->nv[node] = velocity_m_per_s;
}

void Simulation::clamp_straw_end(std::size_t straw, bool last_end) {
  State& s = *m_state;
  StrawModel& m = s.straws.at(straw);
  if (m.node_count < 2) return;
  const std::uint32_t a = last_end ? m.first_node + m.node_count - 1 : m.first_node;
  const std::uint32_t b = last_end ? a - 1 : a + 1;
  set_node_fixed(a, true);
  if (last_end) {
    m.clamped_end = true;
    m.clamp_end_direction = (s.nx[a] - s.nx[b]).normalized();
  } else {
    m.clamped_start = true;
    m.clamp_start_direction = (s.nx[b] - s.nx[a]).normalized();
  }
  s.compute_forces(s.time, 0.0);
}

void Simulation::set_background_damping(double rate_per_s) { m_state->background_damping = rate_per_s; }

Simulation::NeighbourPairs Simulation::neighbour_pairs(bool brute_force) const {
  const State& s = *m_state;
  NeighbourPairs out;
  const std::size_t n = s.sx.size();
  const auto ns = static_cast<std::uint32_t>(s.segment_count());
  auto ordered = [](std::uint32_t a, std::uint32_t b) { return a < b ? std::pair{a, b} : std::pair{b, a}; };
  if (brute_force) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        if (s.sphere_pair_near(i, j)) out.sphere_sphere.push_back(ordered(s.s_id[i], s.s_id[j]));
      }
      for (std::uint32_t g = 0; g < ns; ++g) {
        if (s.sphere_segment_near(i, g)) out.sphere_segment.emplace_back(s.s_id[i], g);
      }
    }
    for (std::uint32_t g = 0; g < ns; ++g) {
      for (std::uint32_t h = g + 1; h < ns; ++h) {
        if (s.segment_pair_near(g, h)) out.segment_segment.emplace_back(g, h);
      }
    }
  } else {
    // The search the lists are built with, on grids of its own at the current positions.
    NeighbourGrid sphere_grid, segment_grid;
    std::vector<Vec3> mids;
    s.setup_grids(sphere_grid, segment_grid, mids);
    std::vector<std::uint32_t> cells(n);
    for (std::size_t i = 0; i < n; ++i) cells[i] = sphere_grid.cell_of(s.sx[i]);
    sphere_grid.bin_cells(cells.data(), n);
    segment_grid.bin(mids.data(), mids.size());
    std::vector<std::uint32_t> ss_start, ss_j, sg_start, sg_seg, gg_a, gg_b;
    s.search(sphere_grid, segment_grid, mids, State::Lists{&ss_start, &ss_j, &sg_start, &sg_seg, &gg_a, &gg_b});
    for (std::size_t i = 0; i < n; ++i) {
      for (std::uint32_t p = ss_start[i]; p < ss_start[i + 1]; ++p) {
        out.sphere_sphere.push_back(ordered(s.s_id[i], s.s_id[ss_j[p]]));
      }
      for (std::uint32_t p = sg_start[i]; p < sg_start[i + 1]; ++p) out.sphere_segment.emplace_back(s.s_id[i], sg_seg[p]);
    }
    for (std::size_t p = 0; p < gg_a.size(); ++p) out.segment_segment.emplace_back(gg_a[p], gg_b[p]);
  }
  std::sort(out.sphere_sphere.begin(), out.sphere_sphere.end());
  std::sort(out.sphere_segment.begin(), out.sphere_segment.end());
  std::sort(out.segment_segment.begin(), out.segment_segment.end());
  return out;
}

std::size_t Simulation::memory_bytes() const { return m_state->memory(); }

}  // namespace winnow::engine
