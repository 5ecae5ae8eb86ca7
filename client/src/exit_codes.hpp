// SPDX-License-Identifier: MIT
#pragma once
// The exit codes of `winnow` (README "Client CLI"); scripts may rely on them.
namespace winnow::client::exit_code {
inline constexpr int ok = 0;              ///< done / accepted / printed
inline constexpr int job_not_done = 1;    ///< the job was rejected, failed or cancelled (eval: some lines)
inline constexpr int usage = 2;           ///< bad arguments or a bad input file
inline constexpr int no_answer = 3;       ///< no server answered in time, or the job is unknown
inline constexpr int bus_error = 4;       ///< DDS, file or archive error
inline constexpr int interrupted = 130;   ///< SIGINT
}  // namespace winnow::client::exit_code
