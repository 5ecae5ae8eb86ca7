// SPDX-License-Identifier: MIT
#pragma once
// The XDMF sidecar of an archive with snapshots (README "Archive": `<id>.xmf`, for ParaView), and
// the straw polylines that both the archive (its `straw_polylines` datasets) and the sidecar use.
// Internal to winnow::archive.

#include "winnow/archive/archive.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace winnow::archive::detail {


// The straws of a snapshot as XDMF polylines: one polyline per straw through its nodes in order
// (straw i: straw_nodes rows offsets[i] .. offsets[i+1] − 1). Straws of one node count (every
// experiment's: straw_segments + 1) are a Polyline topology, a (straws × nodes) table of node
// indices; straws that differ are a Mixed topology, per straw the cell type 2 (polyline), its node
// count and its node indices (XDMF model and format, "Topology": Polyline needs NodesPerElement,
// Mixed gives each cell's type and, for a polyline, its node count).
struct StrawPolylines {
  std::vector<std::int64_t> connectivity;
  std::size_t straws = 0;
  std::size_t nodes_per_straw = 0;  ///< 0: the straws differ, Mixed
};

[[nodiscard]] StrawPolylines straw_polylines(const SnapshotRecord& s);

/// Writes `<job_id>.xmf` in `temporaries`, fsyncs it and renames it into `dir`, over any older sidecar.
void write_xdmf(const std::filesystem::path& dir, const JobRecord& record, const std::filesystem::path& temporaries);

}  // namespace winnow::archive::detail
