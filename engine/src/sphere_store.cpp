// SPDX-License-Identifier: MIT
#include "sphere_store.hpp"

#include <type_traits>

namespace winnow::engine {

std::uint32_t SphereStore::add(const SphereSpec& s, const LateralPeriod& period) {
  for_each_field([](auto& field) { field.emplace_back(); });
  const std::size_t i = size() - 1;
  x[i] = s.position;
  if (period.periodic) period.wrap(x[i]);
  v[i] = s.velocity;
  w[i] = s.angular_velocity;
  force[i].setZero();
  torque[i].setZero();
  external[i].setZero();
  x_at_build[i] = x[i];
  radius_m[i] = s.radius_m;
  mass_kg[i] = s.mass_kg;
  inv_mass[i] = 1.0 / s.mass_kg;
  inv_inertia[i] = 1.0 / (0.4 * s.mass_kg * s.radius_m * s.radius_m);
  id[i] = m_next_id++;
  material[i] = s.material;
  slots[i] = SphereSlots{};
  if (rolling) slot_rolling[i] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  return id[i];
}

void SphereStore::permute(const std::vector<std::uint32_t>& order, int threads) {
  const auto n = static_cast<std::ptrdiff_t>(size());
  for_each_field([&](auto& field) {
    std::remove_reference_t<decltype(field)> moved(static_cast<std::size_t>(n));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) moved[static_cast<std::size_t>(i)] = field[order[static_cast<std::size_t>(i)]];
    field.swap(moved);
  });
}

bool SphereStore::keep_only(const std::vector<std::uint8_t>& keep) {
  const std::size_t n = size();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) kept += keep[i] ? 1 : 0;
  if (kept == n) return false;
  for_each_field([&](auto& field) {
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (keep[i]) field[k++] = field[i];
    }
    field.resize(kept);
  });
  return true;
}

std::size_t SphereStore::memory_bytes() const {
  std::size_t b = 0;
  for_each_field([&b](const auto& field) { b += bytes_of(field); });
  return b;
}

}  // namespace winnow::engine
