// SPDX-License-Identifier: MIT
#pragma once
// The HDF5 archive of one job (DESIGN §3.3), one file per job, `<dir>/<job id>.h5`:
//   /job/{id}/            attributes: request, crop, settings (JSON), server_id, versions, seed,
//                         accepted/started/finished (ISO 8601 UTC), wall_s, steps, dt_s, …,
//                         the settling (settle_s, settle_capped, settle_kinetic_energy_per_body_j)
//                         and the bed at release (bed_height_m, bed_solid_fraction,
//                         bed_kinetic_energy_j, bed_mean_abs_cos_vertical, bed_box_z_m)
//     curve               (n × 2) float64: t [s], S [-]     chunked, shuffle + deflate;
//                         attributes columns ["t_s", "S"], units ["s", "1"]
//     fit                 group, attributes: model, a, b, a_stderr, b_stderr, r2, rmse,
//                         t50_fit_s, t80_fit_s, t90_fit_s, converged, message (the Weibull
//                         fit), and t50_raw_s, t80_raw_s, t90_raw_s (NaN = not defined)
//       logistic          group, the same attributes of the logistic fit (no t*_raw)
//     straw_passed        (m × 11) float64, one row per straw through the grating, as it left
//                         (box frame, bar tops at z = 0): t [s], mass [kg], x, y, z [m] (centre
//                         of mass), axis_x, axis_y, axis_z [1] (unit end-to-end, upwards),
//                         tilt [rad] (to the vertical), max_bend [rad], end_on [1 = tilt ≤ θ*];
//                         attributes columns, units (one string per column), end_on_max_tilt_rad
//                         (θ*); the job group adds straw_passed_count, straw_passed_end_on,
//                         straw_passed_tilted. An archive from before has (m × 2): t, mass.
//     snapshots/{k}/      attribute time_s, box_z_m; sphere_positions (n × 3) [m],
//                         sphere_radii (n × 1) [m], straw_nodes (p × 3) [m], straw_offsets
//                         (straws + 1), straw_polylines (int64, when there are straws: the node
//                         indices of each straw as an XDMF topology, (straws × nodes per straw)
//                         when all have one node count, else the Mixed list 2, count, indices…)
// Booleans (converged, reached_stop_fraction, settle_capped) are HDF5 enums FALSE = 0, TRUE = 1
// over int8 (h5py's numpy.bool_). An archive written before has t50_fit … t90_raw without the
// _s, booleans as uint64 0/1 and a curve without attributes: read_archive reads both.
// plus `<id>.xmf`, an XDMF sidecar for ParaView: two temporal collections with one grid per
// snapshot, "grain" (the spheres as points, attribute radius) and "straw" (one polyline per straw).
// The seal: the file starts with a 512-byte HDF5 user block (HDF5, h5py and h5dump skip it) that
// holds "winnow-archive-seal crc32=<8 hex> size=<bytes>", the CRC-32 of everything after the
// block, written when the file is complete. read_archive checks it before HDF5 parses a byte, so
// a flipped byte or a cut is a clean error: HDF5 1.10.8 itself reads past a buffer on some
// damaged files (a size in the global heap, which holds the JSON strings and has no checksum of
// its own; found by tests/server/archive_fuzz.cpp). Archives are write-once: one changed after
// it was sealed (h5py in r+ mode) fails the check too. A file without a seal (written before
// it, or by another program) is read unchecked.
// The file is written as `<id>.h5.tmp` inside the writer's own temporary folder (TemporaryFolder,
// `<dir>/.winnowd-XXXXXX/`), fsynced, and hard-linked into place only when complete; the link
// fails if the name exists, so an archived result is never overwritten; the folder is fsynced
// after each link and unlink, so a name that appeared survives power loss. HDF5 1.10 is not safe
// from several threads through the C++ API: call these from one thread.

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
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

/// One straw that passed the grating (experiment::StrawPass as plain numbers). Read from an
/// archive written before the orientation was kept, everything after mass_kg is NaN (end_on false).
struct StrawPassRecord {
  static constexpr double not_recorded = std::numeric_limits<double>::quiet_NaN();
  double t_s = 0.0;       ///< since release
  double mass_kg = 0.0;
  std::array<double, 3> position_m{not_recorded, not_recorded, not_recorded};  ///< centre of mass, box frame
  std::array<double, 3> axis{not_recorded, not_recorded, not_recorded};        ///< unit end-to-end, z ≥ 0
  double tilt_rad = not_recorded;      ///< to the vertical
  double max_bend_rad = not_recorded;  ///< largest angle between neighbouring segments
  bool end_on = false;                 ///< tilt_rad ≤ end_on_max_tilt_rad
};

/// How many straws passed, and how; an unclassified row (an older archive) is neither end-on nor tilted.
struct StrawPassCounts {
  std::uint64_t passed = 0, end_on = 0, tilted = 0;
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
  std::vector<StrawPassRecord> straw_passed;
  double straw_end_on_max_tilt_rad = not_recorded;  ///< θ*, the end-on threshold (straw_pass.hpp)
  [[nodiscard]] StrawPassCounts straw_pass_counts() const;
  FitRecord fit;
  std::vector<SnapshotRecord> snapshots;
};

class ArchiveExists : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[nodiscard]] std::filesystem::path archive_path(const std::filesystem::path& dir, const std::string& job_id);

/// The file names of one job's archive are "<id>.h5", its XDMF sidecar "<id>.xmf", its checkpoint
/// while it runs "<id>.ckpt" (winnowd), while it is written "<id>.h5.tmp" (in a TemporaryFolder), a corrupt one moved aside "corrupt/<id>.h5[.N]"
/// (N ≤ 99), and, from builds before the temporary folders, ".<id>.h5.tmp": the longest is the id
/// plus this many bytes.
inline constexpr std::size_t file_name_overhead_bytes = 8;
/// The longest job id whose archive file names fit in the folder `dir` (or, before it exists, in
/// its nearest existing parent): its NAME_MAX (pathconf(_PC_NAME_MAX); 255, the value of Linux
/// file systems, when it cannot say) minus file_name_overhead_bytes — 247 bytes on ext4, xfs,
/// btrfs and tmpfs.
[[nodiscard]] std::size_t max_job_id_bytes(const std::filesystem::path& dir);

/// One writer's folder for half-written archives inside an archive folder: `<dir>/.winnowd-XXXXXX/`
/// (mkdtemp), owned for this object's life through an flock(2) on its `lock` file (which also
/// names the owner, for people). Several servers may share one archive folder: each writes in its
/// own folder, and remove_stale_temporaries() removes only folders whose lock nobody holds, i.e.
/// whose owner has exited or died (the kernel drops an flock with the last descriptor, SIGKILL
/// too), never a live writer's file. The folder is made under its final name but holds no `lock`
/// until its lock is taken (taken on `lock.new`, then renamed), so a cleaner never sees it
/// unlocked. Removed with its contents on destruction.
class TemporaryFolder {
 public:
  /// `owner`: who writes here, e.g. "server s1, pid 1234" (written into the lock file).
  TemporaryFolder(const std::filesystem::path& dir, const std::string& owner);
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
  ~TemporaryFolder();
  [[nodiscard]] const std::filesystem::path& path() const { return m_path; }

 private:
  std::filesystem::path m_path;
  int m_lock_fd = -1;
};

/// Writes the job's archive (and XDMF sidecar when it has snapshots); returns the final path.
/// The temporary file goes into `temporaries` (a TemporaryFolder of `dir`), or, when null, into
/// one made for this call. Throws ArchiveExists when the name `<id>.h5` exists (whatever it
/// holds: see finished_archive_problem), std::runtime_error on I/O errors (ENOSPC, EIO, a failed
/// fsync: the temporary is removed, and a retry writes the whole file again — after a failed
/// fsync the kernel may have dropped the dirty pages, so fsync again would prove nothing).
std::filesystem::path write_archive(const std::filesystem::path& dir, const JobRecord& record,
                                    const TemporaryFolder* temporaries = nullptr);

/// Reads an archive back (snapshots included when `with_snapshots`). Throws std::runtime_error
/// for a file that is not one (not HDF5, truncated, a dataset of the wrong rank, shape or size,
/// an attribute that is not one value, snapshot offsets out of range), naming the dataset or
/// attribute; never reads past what it allocated.
[[nodiscard]] JobRecord read_archive(const std::filesystem::path& file, bool with_snapshots = false);

/// Seals a complete archive file made with the 512-byte user block (write_archive does it; a test
/// that changes an archive through the HDF5 API seals it again to reach the reader's other checks).
void seal_archive(const std::filesystem::path& file);

/// Why `file` is not the finished archive of job `job_id` (it does not open, it is truncated,
/// holds another job, or has no curve or fit), or nullopt when it is one.
[[nodiscard]] std::optional<std::string> finished_archive_problem(const std::filesystem::path& file,
                                                                  const std::string& job_id);

/// Moves a file that is not a finished archive out of the way: `<dir>/corrupt/<id>.h5`, or
/// `<id>.h5.N` when taken (N = 2…99), never over another file; returns the new path.
std::filesystem::path move_aside_corrupt(const std::filesystem::path& dir, const std::string& job_id);

/// Removes what writers that are gone left behind: TemporaryFolders nobody holds, and
/// `.<id>.h5.tmp` files of builds before them when older than an hour (a live writer of such a
/// build finishes a file in seconds; a younger one may be its live file). Returns how many
/// temporary files it removed.
std::size_t remove_stale_temporaries(const std::filesystem::path& dir);

/// fsync(2) of a folder, so that names made or removed in it survive power loss; throws
/// std::runtime_error naming the folder when it fails.
void sync_folder(const std::filesystem::path& dir);

}  // namespace winnow::archive

namespace winnow::archive {
/// "HDF5 1.10.8" — the library this was built with.
[[nodiscard]] std::string hdf5_version();
}  // namespace winnow::archive
