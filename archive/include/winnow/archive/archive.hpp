// SPDX-License-Identifier: MIT
#pragma once
// The HDF5 archive of one job (DESIGN §3.3), one file per job, `<dir>/<job id>.h5`:
//   /job/{id}/            attributes: request, crop, settings (JSON), server_id, versions, seed,
//                         accepted/started/finished (ISO 8601 UTC), wall_s, steps, dt_s, …,
//                         the settling (settle_s, settle_capped, settle_kinetic_energy_per_body_j)
//                         and the bed at release (bed_height_m, bed_solid_fraction,
//                         bed_kinetic_energy_j, bed_mean_abs_cos_vertical, bed_box_z_m)
//     curve               (n × 2) float64: t [s], S [-]     chunked, shuffle + deflate
//     fit                 group, attributes: model, a, b, a_stderr, b_stderr, r2, rmse,
//                         t50_fit, t80_fit, t90_fit, converged, message (the Weibull fit), and
//                         t50_raw, t80_raw, t90_raw (NaN = not defined)
//       logistic          group, the same attributes of the logistic fit (no t*_raw)
//     straw_passed        (m × 2) float64: t [s], mass [kg]
//     snapshots/{k}/      attribute time_s, box_z_m; sphere_positions (n × 3) [m],
//                         sphere_radii (n) [m], straw_nodes (p × 3) [m], straw_offsets (straws + 1)
// plus `<id>.xmf`, an XDMF sidecar with one grid per snapshot (grains as points) for ParaView.
// The file is written as `.<id>.h5.tmp` and hard-linked into place only when complete; the link
// fails if the name exists, so an archived result is never overwritten. HDF5 1.10 is not safe
// from several threads through the C++ API: call these from one thread.

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace winnow::archive {

/// One model's fit of the curve (analysis::CurveFit as plain numbers).
struct ModelFitRecord {
  std::string model;
  double a = 0.0, b = 0.0, a_stderr = 0.0, b_stderr = 0.0, r2 = 0.0, rmse = 0.0;
  double t50_fit_s = 0.0, t80_fit_s = 0.0, t90_fit_s = 0.0;  ///< NaN = not defined
  bool converged = false;
  std::string message;  ///< why there is no converged fit, or empty
};

/// The curve's summary (analysis::CurveSummary, as winnow-run reports it too): the Weibull fit in
/// the inherited fields (the names clients and tests read), the raw crossing times and the
/// logistic fit. An archive written before the logistic was kept reads back with NaN there.
struct FitRecord : ModelFitRecord {
  FitRecord() {
    model = "weibull";
    logistic.model = "logistic";
  }
  double t50_raw_s = 0.0, t80_raw_s = 0.0, t90_raw_s = 0.0;  ///< NaN = never reached
  ModelFitRecord logistic;
};

struct SnapshotRecord {
  double time_s = 0.0;
  double box_z_m = 0.0;
  std::vector<std::array<double, 3>> sphere_positions_m;
  std::vector<double> sphere_radii_m;
  std::vector<std::array<double, 3>> straw_nodes_m;   ///< all straws' nodes, straw after straw
  std::vector<std::uint64_t> straw_offsets;           ///< straw i: nodes [offsets[i], offsets[i+1])
};

struct JobRecord {
  std::string job_id;
  std::string request_json;    ///< the request as received (IDL → JSON)
  std::string crop_json;       ///< the resolved crop set, every field
  std::string settings_json;   ///< the resolved settings, every field
  std::string server_id;
  std::string versions;        ///< "winnow 0.1.0; Cyclone DDS 0.10.2; HDF5 1.10.8"
  std::string accepted_utc, started_utc, finished_utc;
  std::uint64_t seed = 0;
  double wall_s = 0.0;
  std::uint64_t steps = 0;
  double dt_s = 0.0;
  double released_grain_mass_kg = 0.0;
  double straw_mass_kg = 0.0;
  std::uint64_t grain_count = 0, straw_count = 0;
  bool reached_stop_fraction = false;
  // The settling and the bed at release (experiment::ExperimentResult, BedState); an archive
  // written before they were kept reads back NaN and settle_capped = false.
  static constexpr double not_recorded = std::numeric_limits<double>::quiet_NaN();
  double settle_s = not_recorded;
  bool settle_capped = false;
  double settle_kinetic_energy_per_body_j = not_recorded;
  double bed_height_m = not_recorded;
  double bed_solid_fraction = not_recorded;
  double bed_kinetic_energy_j = not_recorded;
  double bed_mean_abs_cos_vertical = not_recorded;
  double bed_box_z_m = not_recorded;
  std::vector<double> t_s, fraction;
  std::vector<double> straw_passed_t_s, straw_passed_mass_kg;
  FitRecord fit;
  std::vector<SnapshotRecord> snapshots;
};

class ArchiveExists : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[nodiscard]] std::filesystem::path archive_path(const std::filesystem::path& dir, const std::string& job_id);

/// Writes the job's archive (and XDMF sidecar when it has snapshots); returns the final path.
/// Throws ArchiveExists when the job is already archived, std::runtime_error on I/O errors.
std::filesystem::path write_archive(const std::filesystem::path& dir, const JobRecord& record);

/// Reads an archive back (snapshots included when `with_snapshots`). Throws std::runtime_error.
[[nodiscard]] JobRecord read_archive(const std::filesystem::path& file, bool with_snapshots = false);

/// Removes temporary files left by a crash (`.*.h5.tmp`); returns how many.
std::size_t remove_stale_temporaries(const std::filesystem::path& dir);

}  // namespace winnow::archive

namespace winnow::archive {
/// "HDF5 1.10.8" — the library this was built with.
[[nodiscard]] std::string hdf5_version();
}  // namespace winnow::archive
