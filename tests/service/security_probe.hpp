// SPDX-License-Identifier: MIT
#pragma once
// The DDS Security modes of service_probe (security_probe.cpp; README "Security").

#include <cstdint>
#include <string>

namespace winnow::probe {

/// Every client and server endpoint of the bus for `seconds`; prints how many endpoints of other
/// participants each matched. 0 when none did (run without a Security configuration against
/// secure servers: an unauthenticated participant).
int unauthenticated(std::uint32_t domain, double seconds);

/// Tries to write, as whatever identity CYCLONEDDS_URI gives it, a done JobClaim (server
/// "forger"), a cancelled JobStatus and a failed JobResult for `job_id` in `server_id`'s name, and
/// a ServerInfo namesake of `server_id`; prints each outcome. 0 when every writer was refused.
int forge(std::uint32_t domain, const std::string& job_id, const std::string& server_id);

/// Discovery (participant creation → a server's request reader and status writer matched) and
/// `count` round trips (a request rejected at admission → its rejected status), written in the
/// partition of $WINNOW_IDENTITY when set; prints a JSON summary.
int round_trip(std::uint32_t domain, int count);

}  // namespace winnow::probe
