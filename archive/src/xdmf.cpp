// SPDX-License-Identifier: MIT
#include "xdmf.hpp"

#include "archive_folder.hpp"
#include "sealed_file.hpp"

#include <cerrno>
#include <charconv>
#include <fstream>
#include <stdexcept>
#include <string>

namespace winnow::archive::detail {

namespace fs = std::filesystem;

constexpr std::int64_t xdmf_polyline_cell = 2;

StrawPolylines straw_polylines(const SnapshotRecord& s) {
  StrawPolylines out;
  if (s.straw_offsets.size() < 2) return out;
  out.straws = s.straw_offsets.size() - 1;
  out.nodes_per_straw = s.straw_offsets[1] - s.straw_offsets[0];
  for (std::size_t i = 0; i < out.straws; ++i) {
    if (s.straw_offsets[i + 1] - s.straw_offsets[i] != out.nodes_per_straw) out.nodes_per_straw = 0;
  }
  for (std::size_t i = 0; i < out.straws; ++i) {
    const std::uint64_t first = s.straw_offsets[i], last = s.straw_offsets[i + 1];
    if (out.nodes_per_straw == 0) {
      out.connectivity.push_back(xdmf_polyline_cell);
      out.connectivity.push_back(static_cast<std::int64_t>(last - first));
    }
    for (std::uint64_t j = first; j < last; ++j) out.connectivity.push_back(static_cast<std::int64_t>(j));
  }
  return out;
}

namespace {

// The shortest text that reads back as the same double (XDMF Time values are compared to time_s).
std::string exact(double x) {
  char text[32];
  const auto [end, error] = std::to_chars(text, text + sizeof text, x);
  return error == std::errc() ? std::string(text, end) : std::to_string(x);
}

}  // namespace

// Written in the temporary folder, fsynced and renamed over any older sidecar (a sidecar only
// points into the archive; the archive itself is never replaced). Two temporal collections, one
// grid per snapshot each: "grain" (the spheres as points with their radius) and "straw" (the
// straws as polylines; a snapshot without straws has no straw grid). ParaView's XDMF reader
// shows them as two blocks with one time step per snapshot.
void write_xdmf(const fs::path& dir, const JobRecord& record, const fs::path& temporaries) {
  const fs::path file = temporaries / (record.job_id + ".xmf");
  {
    std::ofstream out(file);
    const std::string h5 = archive_path(".", record.job_id).filename().string();
    auto base = [&](std::size_t k) { return h5 + ":/job/" + record.job_id + "/snapshots/" + std::to_string(k); };
    auto floats = [](std::size_t rows, const char* columns) {
      return "<DataItem Dimensions=\"" + std::to_string(rows) + columns +
             "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">";
    };
    out << "<?xml version=\"1.0\"?>\n<Xdmf Version=\"3.0\"><Domain>\n"
        << "<Grid Name=\"grain\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < record.snapshots.size(); ++k) {
      const auto& s = record.snapshots[k];
      const std::size_t n = s.sphere_positions_m.size();
      out << " <Grid Name=\"grain_" << k << "\"><Time Value=\"" << exact(s.time_s) << "\"/>\n"
          << "  <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\"/>\n"
          << "  <Geometry GeometryType=\"XYZ\">" << floats(n, " 3") << base(k) << "/sphere_positions</DataItem></Geometry>\n"
          << "  <Attribute Name=\"radius\" Center=\"Node\">" << floats(n, " 1") << base(k)
          << "/sphere_radii</DataItem></Attribute>\n </Grid>\n";
    }
    out << "</Grid>\n<Grid Name=\"straw\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < record.snapshots.size(); ++k) {
      const auto& s = record.snapshots[k];
      const StrawPolylines p = straw_polylines(s);
      if (p.straws == 0) continue;
      out << " <Grid Name=\"straw_" << k << "\"><Time Value=\"" << exact(s.time_s) << "\"/>\n";
      if (p.nodes_per_straw > 0) {
        out << "  <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << p.straws << "\" NodesPerElement=\""
            << p.nodes_per_straw << "\"><DataItem Dimensions=\"" << p.straws << " " << p.nodes_per_straw;
      } else {
        out << "  <Topology TopologyType=\"Mixed\" NumberOfElements=\"" << p.straws << "\"><DataItem Dimensions=\""
            << p.connectivity.size();
      }
      out << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">" << base(k) << "/straw_polylines</DataItem></Topology>\n"
          << "  <Geometry GeometryType=\"XYZ\">" << floats(s.straw_nodes_m.size(), " 3") << base(k)
          << "/straw_nodes</DataItem></Geometry>\n </Grid>\n";
    }
    out << "</Grid>\n</Domain></Xdmf>\n";
    out.close();
    if (!out) throw std::runtime_error("cannot write " + file.string() + io_error_note(errno));
  }
  sync_file(file);
  fs::rename(file, dir / (record.job_id + ".xmf"));
}

}  // namespace winnow::archive::detail
