// SPDX-License-Identifier: MIT
#pragma once
// A checkpoint file: one engine::StateRecord (a run's whole state as named arrays, experiment.hpp
// "Checkpoints") in HDF5, sealed as an archive is (archive.hpp: CRC-32 and size in the user block).
//   /checkpoint              attributes format = "winnow-checkpoint", file_version = 1
//     <field name>           (rows × columns) float64, uint64, uint32 or uint8, one per field
// Written as `<file>.tmp` beside it, sealed, fsynced, renamed over `<file>`, the folder fsynced:
// the name always holds a complete checkpoint, the last one written whole. Read back strictly (a
// hostile input): the seal first, so a cut or flipped byte is a clean error before HDF5 parses a
// byte; then every dataset's rank, type and stored size. What the fields mean is checked by the
// reader of the record (experiment::run_experiment, engine::Simulation::restore).

#include "winnow/engine/state_record.hpp"

#include <filesystem>

namespace winnow::archive {

/// Writes `record` to `file` (tmp, seal, fsync, rename, fsync of the folder); returns the bytes
/// written. The temporary is `<file>.tmp`, or `<temporaries>/<file name>` (a TemporaryFolder
/// in the same folder: writers sharing the folder never share a temporary, and one a dead writer
/// left is cleaned with its folder). Throws std::runtime_error naming the file on any I/O error
/// (the temporary removed).
std::uintmax_t write_checkpoint(const std::filesystem::path& file, const engine::StateRecord& record,
                                const std::filesystem::path& temporaries = {});

/// Reads a checkpoint written by write_checkpoint. Throws std::runtime_error naming the file and
/// what is wrong (missing, not sealed, a seal that fails, not a checkpoint, a dataset of another
/// rank, type or size); never reads past what it allocated.
[[nodiscard]] engine::StateRecord read_checkpoint(const std::filesystem::path& file);

}  // namespace winnow::archive
