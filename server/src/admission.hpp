// SPDX-License-Identifier: MIT
#pragma once
// Admission: the rules a job request must pass before the server takes it on (README "Service",
// step 2) — the job id (its length: the archive's file names must fit), the sizes of untrusted strings, a crop set it names (a request waits
// crop_set_wait_s for its set), experiment::validate() and the server's limits through
// resolve_request(), and the room in the queue. It owns the crop sets received and the requests
// waiting for theirs. It returns a verdict and publishes nothing; the caller acts on it.

#include "server_support.hpp"

#include "winnow/experiment/experiment.hpp"
#include "winnow/msg/topics.hpp"
#include "winnow/server/server_config.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace winnow::server {

struct Verdict {
  enum class Kind {
    ignore,  ///< nothing to do: a re-delivery, or an id no status can be published under
    reject,  ///< publish a rejected status with `reason`
    wait,    ///< held until its crop set arrives (check_waiting() returns it again)
    admit,   ///< valid: `request` and `config` are the job
  };
  Kind kind = Kind::ignore;
  std::string id;
  std::string reason;                   ///< reject: the field and why; ignore: a log line, or empty
  /// reject: false when the id is too long to hold its status for the retention (over
  /// max_string_bytes): rejected is published and the instance unregistered at once.
  bool keep = true;
  nlohmann::json request;               ///< admit: the request as JSON
  std::optional<experiment::ValidExperiment> config;  ///< admit: resolved and validated
};

class Admission {
 public:
  explicit Admission(const ServerConfig& config);

  /// A request as it arrives. `known(id)` says whether the server already has the job (it logs why);
  /// it is asked only about a well-formed id, before the fields are looked at. `writer`: the
  /// identity of its writer; with owner_from_identity it is the job's owner (a request naming
  /// another owner, or without a writer identity, is rejected).
  [[nodiscard]] Verdict check(const msg::JobRequest& request, const std::string& writer,
                              const std::function<bool(const std::string&)>& known);
  /// The waiting requests whose crop set has arrived (unless expired_only) or whose wait is over,
  /// each resolved: admit or reject.
  [[nodiscard]] std::vector<Verdict> check_waiting(bool expired_only);
  /// Resolves a request against the crop sets: admit or reject.
  [[nodiscard]] Verdict resolve(const std::string& id, const nlohmann::json& request) const;
  /// The reason to reject a job when `queued` jobs fill the queue; nullopt while there is room.
  /// `elected`: this server won the job's election (another server may have room).
  [[nodiscard]] std::optional<std::string> queue_full(std::size_t queued, bool elected) const;
  [[nodiscard]] bool waiting(const std::string& id) const { return m_waiting.contains(id); }

  /// Stores a crop set as received; returns its id and JSON form, or nullopt (and the `problem`,
  /// naming the field) when its id is empty, a name is oversized or a string is not UTF-8.
  std::optional<std::pair<std::string, nlohmann::json>> store_crop_set(const msg::CropParameterSet& set,
                                                                       std::string& problem);
  /// Stores a crop set from the journal.
  void restore_crop_set(const std::string& id, nlohmann::json value) { m_crop_sets[id] = std::move(value); }
  [[nodiscard]] std::vector<std::string> crop_set_names() const;
  /// The crop sets held: set id → {"preset", "description", "crop"}.
  [[nodiscard]] const std::map<std::string, nlohmann::json>& crop_sets() const { return m_crop_sets; }

 private:
  struct Waiting {
    nlohmann::json request;
    Clock::time_point deadline;
  };
  const ServerConfig& m_config;
  /// The longest job id accepted: archive::max_job_id_bytes() of the archive folder, or
  /// max_string_bytes when that is less; m_id_limit_why says which, for the rejection.
  std::size_t m_max_id_bytes;
  std::string m_id_limit_why;
  std::map<std::string, nlohmann::json> m_crop_sets;  ///< set id → {"preset", "description", "crop"}
  std::map<std::string, Waiting> m_waiting;           ///< requests waiting for their crop set
};

}  // namespace winnow::server
