// SPDX-License-Identifier: MIT
#include "pair_lists.hpp"

#include "state_fields.hpp"

#include "winnow/engine/contact_geometry.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <utility>

namespace winnow::engine {

// ---------------------------------------------------------------- the search

namespace {
// The segment grid's cells are half the segments' reach, its stencil ±2 cells: 15.6 reach³ of
// candidates per row against 27 reach³ for ±1 cell of full width, the same rows (every pair within
// reach is a candidate either way; the exact test decides and each row is sorted). Measured by
// perf on workload (b) of winnow-bench (the same bits on all three): the segment rows cost 0.94–0.96×
// the ±1 stencil's with ±2, 1.15–1.19× with ±3 (each (y, z) row of the stencil is one run of items,
// and short runs cost more than the candidates they save). The sphere grid keeps ±1.
constexpr int segment_stencil = 2;
}  // namespace

bool SearchScene::sphere_pair_near(std::size_t i, std::size_t j) const {
  const Vec3 d = period.minimum_image(spheres.x[i] - spheres.x[j]);
  const double reach = spheres.radius_m[i] + spheres.radius_m[j] + skin_m;
  return d.squaredNorm() < reach * reach;
}

bool SearchScene::sphere_segment_near(std::size_t i, std::uint32_t g) const {
  const std::uint32_t a = straws.seg_node[g];
  const Vec3& xi = spheres.x[i];
  const Vec3 shift = period.image_shift(xi - straws.segment_midpoint(g));
  const Vec3 p0 = straws.x[a] - shift;
  const Vec3 d = straws.x[a + 1] - straws.x[a];
  const double t = closest_parameter_on_segment(xi, p0, d);
  const double reach = spheres.radius_m[i] + straws.segment_radius_m(g) + skin_m;
  return (xi - (p0 + t * d)).squaredNorm() < reach * reach;
}

bool SearchScene::segment_pair_near(std::uint32_t g, std::uint32_t h) const {
  if (straws.adjacent(g, h)) return false;
  const std::vector<Vec3>& nx = straws.x;
  const std::uint32_t a = straws.seg_node[g], b = straws.seg_node[h];
  const Vec3 shift = period.image_shift(straws.segment_midpoint(g) - straws.segment_midpoint(h));
  const Vec3 q0 = nx[b] - shift;
  const Vec3 q1 = nx[b + 1] - shift;
  const Vec3 d1 = nx[a + 1] - nx[a];
  const Vec3 d2 = q1 - q0;
  const SegmentClosestPoints cp = segment_closest_points(nx[a], d1, q0, d2);
  const double reach = straws.segment_radius_m(g) + straws.segment_radius_m(h) + skin_m;
  return ((nx[a] + cp.s * d1) - (q0 + cp.t * d2)).squaredNorm() < reach * reach;
}

void SearchScene::setup_grids(NeighbourGrid& sgrid, NeighbourGrid& ggrid, std::vector<Vec3>& mids) const {
  // The extent of the bodies, as min/max reductions (exact, so any thread count finds the same).
  constexpr double inf = std::numeric_limits<double>::infinity();
  double lo_x = inf, lo_y = inf, lo_z = inf, hi_x = -inf, hi_y = -inf, hi_z = -inf;
  double reach = 0.0;  // largest half length + radius of a segment, as it is now
  double r_max = 0.0;
  const std::size_t ns = straws.segment_count();
  mids.resize(ns);
  const auto ni = static_cast<std::ptrdiff_t>(spheres.size());
  const auto nsi = static_cast<std::ptrdiff_t>(ns);
#pragma omp parallel num_threads(threads) reduction(min : lo_x, lo_y, lo_z) reduction(max : hi_x, hi_y, hi_z, reach, r_max)
  {
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
      const Vec3& x = spheres.x[static_cast<std::size_t>(ii)];
      lo_x = std::min(lo_x, x.x()), lo_y = std::min(lo_y, x.y()), lo_z = std::min(lo_z, x.z());
      hi_x = std::max(hi_x, x.x()), hi_y = std::max(hi_y, x.y()), hi_z = std::max(hi_z, x.z());
      r_max = std::max(r_max, spheres.radius_m[static_cast<std::size_t>(ii)]);
    }
#pragma omp for schedule(static)
    for (std::ptrdiff_t gg = 0; gg < nsi; ++gg) {
      const auto g = static_cast<std::uint32_t>(gg);
      const std::uint32_t a = straws.seg_node[g];
      Vec3 mid = straws.segment_midpoint(g);
      reach = std::max(reach, 0.5 * (straws.x[a + 1] - straws.x[a]).norm() + straws.segment_radius_m(g));
      if (period.periodic) period.wrap(mid);
      mids[g] = mid;
      lo_x = std::min(lo_x, mid.x()), lo_y = std::min(lo_y, mid.y()), lo_z = std::min(lo_z, mid.z());
      hi_x = std::max(hi_x, mid.x()), hi_y = std::max(hi_y, mid.y()), hi_z = std::max(hi_z, mid.z());
    }
  }
  Vec3 lo(lo_x, lo_y, lo_z), hi(hi_x, hi_y, hi_z);
  if (!(lo.z() <= hi.z())) {
    lo.setZero();
    hi.setZero();
  }
  for (int a = 0; a < 2; ++a) {
    const double len = a == 0 ? period.length_x_m : period.length_y_m;
    if (period.periodic) {
      lo[a] = 0.0;
      hi[a] = len;
    } else {
      lo[a] = std::max(lo[a], 0.0);
      hi[a] = std::min(std::max(hi[a], lo[a]), len);
    }
  }
  const std::array<bool, 3> per{period.periodic, period.periodic, false};
  sgrid.setup(lo, hi, per, 2.0 * r_max + skin_m, std::max<std::size_t>(2 * spheres.size() + 64, 64));
  const double seg_cell = std::max(2.0 * reach, reach + r_max) + skin_m;
  ggrid.setup(lo, hi, per, seg_cell, std::max<std::size_t>(2 * ns + 64, 64), segment_stencil);
}

void SearchScene::search(const NeighbourGrid& sgrid, const NeighbourGrid& ggrid, const std::vector<Vec3>& mids,
                         Found& out) const {
  const std::size_t n = spheres.size();
  const std::size_t ns = straws.segment_count();
  const std::vector<Vec3>& sx = spheres.x;
  // Each row is found on its own (its stencil of cells, its entries sorted) and build_rows joins
  // the rows in order: the lists of a serial search, on any number of threads.
  const std::vector<std::uint32_t>& sitems = sgrid.items();
  auto sphere_row = [&](std::size_t i, std::vector<std::uint32_t>& row) {
    const std::size_t row_begin = row.size();
    sgrid.for_each_neighbour_run(sgrid.cell_of(sx[i]), [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t k = begin; k < end; ++k) {
        const std::uint32_t j = sitems[k];
        if (j > i && sphere_pair_near(i, j)) row.push_back(j);
      }
    });
    std::sort(row.begin() + static_cast<std::ptrdiff_t>(row_begin), row.end());
  };
  build_rows(n, sphere_row, out.ss_start, out.ss_j, threads, out.blocks);
  out.sg_start.assign(n + 1, 0);
  out.sg_seg.clear();
  out.gg_start.assign(ns + 1, 0);
  out.gg_a.clear();
  out.gg_b.clear();
  if (ns == 0) return;
  // Bounding sphere and bounding box of each segment's capsule about its midpoint (half length
  // + radius; half the axis's extent + radius along each axis): a candidate whose spheres, or
  // whose boxes along some axis, are further apart than the skin cannot pass the exact capsule
  // test, so it is rejected before the closest-point computation (same lists). For segments of
  // the default straw in a bed the boxes reject about three quarters of what passes the spheres.
  std::vector<double>& bound = out.bound;
  std::vector<Vec3>& extent = out.extent;
  bound.resize(ns);
  extent.resize(ns);
  const auto nsi = static_cast<std::ptrdiff_t>(ns);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::ptrdiff_t gg = 0; gg < nsi; ++gg) {
    const auto g = static_cast<std::uint32_t>(gg);
    const std::uint32_t a = straws.seg_node[g];
    const Vec3 d = straws.x[a + 1] - straws.x[a];
    const double R = straws.segment_radius_m(g);
    bound[g] = 0.5 * d.norm() + R;
    extent[g] = 0.5 * d.cwiseAbs() + Vec3::Constant(R);
  }
  constexpr double bound_margin = 1.0 + 1e-9;  // keep borderline pairs for the exact test
  const std::vector<std::uint32_t>& gitems = ggrid.items();
  auto sphere_segment_row = [&](std::size_t i, std::vector<std::uint32_t>& row) {
    const std::size_t row_begin = row.size();
    ggrid.for_each_neighbour_run(ggrid.cell_of(sx[i]), [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t k = begin; k < end; ++k) {
        const std::uint32_t g = gitems[k];
        const double far = (spheres.radius_m[i] + bound[g] + skin_m) * bound_margin;
        if (period.minimum_image(sx[i] - mids[g]).squaredNorm() > far * far) continue;
        if (sphere_segment_near(i, g)) row.push_back(g);
      }
    });
    std::sort(row.begin() + static_cast<std::ptrdiff_t>(row_begin), row.end());
  };
  build_rows(n, sphere_segment_row, out.sg_start, out.sg_seg, threads, out.blocks);
  auto segment_row = [&](std::size_t gi, std::vector<std::uint32_t>& row) {
    const auto g = static_cast<std::uint32_t>(gi);
    const std::size_t row_begin = row.size();
    ggrid.for_each_neighbour_run(ggrid.cell_of(mids[g]), [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t k = begin; k < end; ++k) {
        const std::uint32_t h = gitems[k];
        if (h <= g) continue;
        const double far = (bound[g] + bound[h] + skin_m) * bound_margin;
        const Vec3 dm = period.minimum_image(mids[g] - mids[h]);
        if (dm.squaredNorm() > far * far) continue;
        const Vec3 box = (extent[g] + extent[h] + Vec3::Constant(skin_m)) * bound_margin;
        if ((dm.cwiseAbs() - box).maxCoeff() > 0.0) continue;
        if (segment_pair_near(g, h)) row.push_back(h);
      }
    });
    std::sort(row.begin() + static_cast<std::ptrdiff_t>(row_begin), row.end());
  };
  build_rows(ns, segment_row, out.gg_start, out.gg_b, threads, out.blocks);
  out.gg_a.resize(out.gg_b.size());
  const std::uint32_t* const gg_start = out.gg_start.data();
  std::uint32_t* const gg_a = out.gg_a.data();
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::ptrdiff_t gg = 0; gg < nsi; ++gg) {
    const auto g = static_cast<std::uint32_t>(gg);
    std::fill(gg_a + gg_start[g], gg_a + gg_start[g + 1], g);
  }
}

// ---------------------------------------------------------------- the lists

void PairLists::rebuild(SphereStore& spheres, StrawStore& straws, const LateralPeriod& period, double skin_m,
                        int threads) {
  const SearchScene scene{spheres, straws, period, skin_m, threads};
  scene.setup_grids(m_sphere_grid, m_segment_grid, m_seg_mid);
  // Sort the spheres by grid cell (stable), carrying every per-sphere array.
  const std::size_t n = spheres.size();
  const auto ni = static_cast<std::ptrdiff_t>(n);
  m_cell.resize(n);
  auto cells_of_spheres = [&] {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::ptrdiff_t i = 0; i < ni; ++i) m_cell[static_cast<std::size_t>(i)] = m_sphere_grid.cell_of(spheres.x[static_cast<std::size_t>(i)]);
  };
  cells_of_spheres();
  m_sphere_grid.bin_cells(m_cell.data(), n, threads);
  spheres.permute(m_sphere_grid.items(), threads);  // items: new → old
  // After the sort, storage index i is the i-th item of the grid: rebin as identity.
  cells_of_spheres();
  m_sphere_grid.bin_cells(m_cell.data(), n, threads);
  m_segment_grid.bin(m_seg_mid.data(), straws.segment_count(), threads);

  scene.search(m_sphere_grid, m_segment_grid, m_seg_mid, m_found);
  transfer_sphere_history(spheres, spheres.rolling, threads);
  transfer_segment_history(spheres, straws, spheres.rolling, threads);
  build_reverse_indices(n, straws.segment_count(), threads);
  spheres.x_at_build = spheres.x;
  straws.x_at_build = straws.x;
  m_list_sphere_id = spheres.id;
  m_list_seg_key = straws.seg_key;
}

void PairLists::transfer_sphere_history(const SphereStore& spheres, bool rolling, int threads) {
  const std::size_t n = spheres.size();
  const std::vector<std::uint32_t>& new_start = m_found.ss_start;
  const std::vector<std::uint32_t>& new_j = m_found.ss_j;
  std::uint32_t max_id = 0;
  for (std::uint32_t id : m_list_sphere_id) max_id = std::max(max_id, id);
  for (std::uint32_t id : spheres.id) max_id = std::max(max_id, id);
  m_old_row_of_id.assign(static_cast<std::size_t>(max_id) + 1, -1);
  for (std::size_t r = 0; r < m_list_sphere_id.size(); ++r) m_old_row_of_id[m_list_sphere_id[r]] = static_cast<std::int32_t>(r);
  const std::size_t np = new_j.size();
  m_new_shear.assign(np, Vec3::Zero());
  if (rolling) m_new_rolling.assign(np, Vec3::Zero());
  m_new_active.assign(np, 0);
  const bool have_old = !ss_start.empty() && ss_start.size() == m_list_sphere_id.size() + 1;
  if (have_old) {
    // Each new pair looks its history up on its own: pairs in parallel, the same result.
    const auto ni = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      for (std::uint32_t p = new_start[i]; p < new_start[i + 1]; ++p) {
        const std::int32_t oa = m_old_row_of_id[spheres.id[i]];
        const std::int32_t ob = m_old_row_of_id[spheres.id[new_j[p]]];
        if (oa < 0 || ob < 0) continue;
        const auto owner = static_cast<std::uint32_t>(std::min(oa, ob));
        const auto other = static_cast<std::uint32_t>(std::max(oa, ob));
        for (std::uint32_t q = ss_start[owner]; q < ss_start[owner + 1]; ++q) {
          if (ss_j[q] == other) {
            if (ss_active[q]) {
              // The stored history belongs to the old (owner, other) orientation.
              const double sign = (oa == static_cast<std::int32_t>(owner)) ? 1.0 : -1.0;
              m_new_shear[p] = sign * ss_shear[q];
              if (rolling) m_new_rolling[p] = sign * ss_rolling[q];
              m_new_active[p] = 1;
            }
            break;
          }
        }
      }
    }
  }
  ss_start.swap(m_found.ss_start);
  ss_j.swap(m_found.ss_j);
  ss_shear.swap(m_new_shear);
  ss_rolling.swap(m_new_rolling);
  ss_active.swap(m_new_active);
  ss_force.resize(ss_j.size());
}

namespace {

/// The tangential (and rolling) histories of a list's active pairs, keyed by stable ids and
/// sorted, so that a new list can look each of its pairs up (pairs whose bodies keep their
/// stable ids).
class KeyedHistory {
 public:
  void add(std::uint64_t a, std::uint64_t b, const Vec3& shear, const Vec3& rolling = Vec3::Zero()) {
    m_entries.push_back({a, b, shear, rolling});
  }
  void sort() { std::sort(m_entries.begin(), m_entries.end()); }
  /// For each new pair p (stable key key_of(p)), the history the old list left, or zero;
  /// `rolling` may be null (pairs without a rolling history).
  template <class KeyOf>
  void carry_over(std::size_t pair_count, KeyOf key_of, std::vector<Vec3>& shear, std::vector<std::uint8_t>& active,
                  int threads, std::vector<Vec3>* rolling = nullptr) const {
    shear.assign(pair_count, Vec3::Zero());
    active.assign(pair_count, 0);
    if (rolling) rolling->assign(pair_count, Vec3::Zero());
    const auto np = static_cast<std::ptrdiff_t>(pair_count);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::ptrdiff_t pp = 0; pp < np; ++pp) {
      const auto p = static_cast<std::size_t>(pp);
      const auto [a, b] = key_of(p);
      const auto it = std::lower_bound(m_entries.begin(), m_entries.end(), Entry{a, b, Vec3::Zero(), Vec3::Zero()});
      if (it != m_entries.end() && it->a == a && it->b == b) {
        shear[p] = it->shear;
        if (rolling) (*rolling)[p] = it->rolling;
        active[p] = 1;
      }
    }
  }

 private:
  struct Entry {
    std::uint64_t a, b;
    Vec3 shear, rolling;
    bool operator<(const Entry& o) const { return a < o.a || (a == o.a && b < o.b); }
  };
  std::vector<Entry> m_entries;
};

}  // namespace

void PairLists::transfer_segment_history(const SphereStore& spheres, const StrawStore& straws, bool rolling,
                                         int threads) {
  // Sphere–segment pairs, keyed (sphere id, segment key), with their rolling history.
  KeyedHistory old;
  if (sg_start.size() == m_list_sphere_id.size() + 1) {
    const bool had_rolling = rolling && sg_rolling.size() == sg_seg.size();
    for (std::size_t r = 0; r + 1 < sg_start.size(); ++r) {
      for (std::uint32_t p = sg_start[r]; p < sg_start[r + 1]; ++p) {
        if (sg_active[p]) {
          old.add(m_list_sphere_id[r], m_list_seg_key[sg_seg[p]], sg_shear[p],
                  had_rolling ? sg_rolling[p] : Vec3(Vec3::Zero()));
        }
      }
    }
  }
  old.sort();
  // The row (sphere) of each new pair.
  std::vector<std::uint32_t>& row = m_sg_row;
  row.resize(m_found.sg_seg.size());
  const auto rows = static_cast<std::ptrdiff_t>(m_found.sg_start.size()) - 1;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::ptrdiff_t ii = 0; ii < rows; ++ii) {
    const auto i = static_cast<std::uint32_t>(ii);
    std::fill(row.begin() + m_found.sg_start[i], row.begin() + m_found.sg_start[i + 1], i);
  }
  old.carry_over(
      row.size(), [&](std::size_t p) { return std::pair<std::uint64_t, std::uint64_t>{spheres.id[row[p]], straws.seg_key[m_found.sg_seg[p]]}; },
      m_new_shear, m_new_active, threads, rolling ? &m_new_rolling : nullptr);
  sg_start.swap(m_found.sg_start);
  sg_seg.swap(m_found.sg_seg);
  sg_shear.swap(m_new_shear);
  if (rolling) sg_rolling.swap(m_new_rolling);
  sg_active.swap(m_new_active);
  sg_force.resize(sg_seg.size());

  // Segment–segment pairs, keyed (segment key, segment key).
  KeyedHistory old_gg;
  for (std::size_t p = 0; p < gg_a.size(); ++p) {
    if (gg_active[p]) old_gg.add(m_list_seg_key[gg_a[p]], m_list_seg_key[gg_b[p]], gg_shear[p]);
  }
  old_gg.sort();
  old_gg.carry_over(
      m_found.gg_a.size(),
      [&](std::size_t p) { return std::pair<std::uint64_t, std::uint64_t>{straws.seg_key[m_found.gg_a[p]], straws.seg_key[m_found.gg_b[p]]}; },
      m_new_shear, m_new_active, threads);
  gg_a.swap(m_found.gg_a);
  gg_b.swap(m_found.gg_b);
  gg_shear.swap(m_new_shear);
  gg_active.swap(m_new_active);
  gg_force.resize(gg_a.size());
  gg_contact.resize(gg_a.size());
}

std::int64_t PairLists::segment_pair_index(std::uint32_t g, std::uint32_t h) const {
  // The list is sorted by (gg_a, gg_b): the search walks g upwards and sorts each row.
  std::size_t lo = 0, hi = gg_a.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (gg_a[mid] < g || (gg_a[mid] == g && gg_b[mid] < h)) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo < gg_a.size() && gg_a[lo] == g && gg_b[lo] == h ? static_cast<std::int64_t>(lo) : -1;
}

void PairLists::build_reverse_indices(std::size_t sphere_count, std::size_t ns, int threads) {
  // start/index of the entries of each owner: a stable counting sort by owner.
  const std::uint32_t* const ss_other = ss_j.data();
  stable_counting_sort(ss_j.size(), sphere_count, [ss_other](std::size_t p) { return ss_other[p]; }, ss_rev_start,
                       ss_rev, threads, m_sort_scratch);
  const std::uint32_t* const sg_segment = sg_seg.data();
  stable_counting_sort(sg_seg.size(), ns, [sg_segment](std::size_t p) { return sg_segment[p]; }, sg_rev_start, sg_rev,
                       threads, m_sort_scratch);
  // Segment–segment: each pair appears under both segments; entry e = 2·pair + side, sorted by
  // the segment of that side.
  const std::uint32_t* const ga = gg_a.data();
  const std::uint32_t* const gb = gg_b.data();
  stable_counting_sort(2 * gg_a.size(), ns, [ga, gb](std::size_t e) { return (e & 1u) ? gb[e >> 1] : ga[e >> 1]; },
                       gg_rev_start, gg_rev, threads, m_sort_scratch);
}

std::size_t PairLists::memory_bytes() const {
  std::size_t b = m_sphere_grid.memory_bytes() + m_segment_grid.memory_bytes() + bytes_of(m_seg_mid) + bytes_of(m_cell);
  b += bytes_of(ss_start) + bytes_of(ss_j) + bytes_of(ss_rev_start) + bytes_of(ss_rev) + bytes_of(ss_shear);
  b += bytes_of(ss_rolling) + bytes_of(ss_active) + bytes_of(ss_force) + bytes_of(m_list_sphere_id);
  b += bytes_of(sg_start) + bytes_of(sg_seg) + bytes_of(sg_rev_start) + bytes_of(sg_rev) + bytes_of(sg_shear);
  b += bytes_of(sg_rolling) + bytes_of(sg_active) + bytes_of(sg_force);
  b += bytes_of(gg_a) + bytes_of(gg_b) + bytes_of(gg_rev_start) + bytes_of(gg_rev) + bytes_of(gg_shear);
  b += bytes_of(gg_active) + bytes_of(gg_force) + bytes_of(gg_contact) + bytes_of(m_list_seg_key);
  for (const auto* v : {&m_found.ss_start, &m_found.ss_j, &m_found.sg_start, &m_found.sg_seg, &m_found.gg_a, &m_found.gg_b}) {
    b += bytes_of(*v);
  }
  b += bytes_of(m_found.gg_start) + bytes_of(m_found.bound) + m_found.blocks.memory_bytes();
  b += bytes_of(m_new_shear) + bytes_of(m_new_rolling) + bytes_of(m_new_active) + bytes_of(m_old_row_of_id);
  b += bytes_of(m_sg_row) + bytes_of(m_sort_scratch);
  return b;
}

void PairLists::save(StateRecord& out, bool rolling) const {
  using state_fields::flatten;
  out.put("engine.pairs.list_sphere_id", m_list_sphere_id);
  out.put("engine.pairs.list_segment_key", m_list_seg_key);
  out.put("engine.pairs.ss_start", ss_start);
  out.put("engine.pairs.ss_j", ss_j);
  out.put("engine.pairs.ss_shear", flatten(ss_shear), 3);
  if (rolling) out.put("engine.pairs.ss_rolling", flatten(ss_rolling), 3);
  out.put("engine.pairs.ss_active", ss_active);
  out.put("engine.pairs.sg_start", sg_start);
  out.put("engine.pairs.sg_seg", sg_seg);
  out.put("engine.pairs.sg_shear", flatten(sg_shear), 3);
  if (rolling) out.put("engine.pairs.sg_rolling", flatten(sg_rolling), 3);
  out.put("engine.pairs.sg_active", sg_active);
  out.put("engine.pairs.gg_a", gg_a);
  out.put("engine.pairs.gg_b", gg_b);
  out.put("engine.pairs.gg_shear", flatten(gg_shear), 3);
  out.put("engine.pairs.gg_active", gg_active);
}

void PairLists::restore(const StateRecord& in, const SphereStore& spheres, const StrawStore& straws, bool current,
                        int threads) {
  namespace f = state_fields;
  const auto& sphere_ids = in.get<std::uint32_t>("engine.pairs.list_sphere_id", 1);
  const auto& segment_keys = in.get<std::uint64_t>("engine.pairs.list_segment_key", 1);
  if (current && (sphere_ids != spheres.id || segment_keys != straws.seg_key)) {
    throw InvalidState("state fields engine.pairs.list_sphere_id and list_segment_key are not the bodies in the box, "
                       "expected them with engine.need_rebuild = 0");
  }
  const std::size_t rows = sphere_ids.size(), ns = segment_keys.size();
  PairLists next;
  const std::size_t nss = in.get<std::uint32_t>("engine.pairs.ss_j", 1).size();
  next.ss_start = f::row_starts(in, "engine.pairs.ss_start", rows, nss);
  next.ss_j = f::indices(in, "engine.pairs.ss_j", nss, rows, "a row of the sphere lists");
  next.ss_shear = f::vec3_rows(in, "engine.pairs.ss_shear", nss);
  if (spheres.rolling) next.ss_rolling = f::vec3_rows(in, "engine.pairs.ss_rolling", nss);
  next.ss_active = f::flags(in, "engine.pairs.ss_active", nss);
  const std::size_t nsg = in.get<std::uint32_t>("engine.pairs.sg_seg", 1).size();
  next.sg_start = f::row_starts(in, "engine.pairs.sg_start", rows, nsg);
  next.sg_seg = f::indices(in, "engine.pairs.sg_seg", nsg, ns, "a segment of the lists");
  next.sg_shear = f::vec3_rows(in, "engine.pairs.sg_shear", nsg);
  if (spheres.rolling) next.sg_rolling = f::vec3_rows(in, "engine.pairs.sg_rolling", nsg);
  next.sg_active = f::flags(in, "engine.pairs.sg_active", nsg);
  const std::size_t ngg = in.get<std::uint32_t>("engine.pairs.gg_a", 1).size();
  next.gg_a = f::indices(in, "engine.pairs.gg_a", ngg, ns, "a segment of the lists");
  next.gg_b = f::indices(in, "engine.pairs.gg_b", ngg, ns, "a segment of the lists");
  // segment_pair_index() searches the list as the search leaves it: sorted by (a, b), a < b.
  for (std::size_t p = 0; p < ngg; ++p) {
    const bool ordered = next.gg_a[p] < next.gg_b[p] &&
                         (p == 0 || next.gg_a[p - 1] < next.gg_a[p] ||
                          (next.gg_a[p - 1] == next.gg_a[p] && next.gg_b[p - 1] < next.gg_b[p]));
    if (!ordered) {
      throw InvalidState("state fields engine.pairs.gg_a, gg_b are not sorted pairs a < b at row " + std::to_string(p));
    }
  }
  next.gg_shear = f::vec3_rows(in, "engine.pairs.gg_shear", ngg);
  next.gg_active = f::flags(in, "engine.pairs.gg_active", ngg);
  next.m_list_sphere_id = sphere_ids;
  next.m_list_seg_key = segment_keys;
  next.ss_force.resize(nss);
  next.sg_force.resize(nsg);
  next.gg_force.resize(ngg);
  next.gg_contact.resize(ngg);
  // The reverse indices of the lists as they were built (over their rows and segments), as the
  // build left them.
  next.build_reverse_indices(rows, ns, threads);
  *this = std::move(next);
}

}  // namespace winnow::engine
