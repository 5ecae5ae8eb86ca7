// SPDX-License-Identifier: MIT
#include "admission.hpp"

#include "winnow/archive/archive.hpp"
#include "winnow/config/untrusted_text.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/server/request_mapping.hpp"

namespace winnow::server {

namespace {

using config::utf8_prefix;

bool valid_id_chars(std::string_view id) {
  if (id.front() == '.') return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                    c == '_' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string join(const std::vector<std::string>& parts, std::size_t limit = 4000) {
  std::string out;
  for (const auto& p : parts) {
    if (!out.empty()) out += "; ";
    out += p;
  }
  if (out.size() > limit) out = out.substr(0, limit) + "…";
  return out;
}

Verdict verdict(Verdict::Kind kind, const std::string& id, std::string reason = {}) {
  Verdict v;
  v.kind = kind;
  v.id = id;
  v.reason = std::move(reason);
  return v;
}

Verdict reject(const std::string& id, std::string reason) { return verdict(Verdict::Kind::reject, id, std::move(reason)); }

}  // namespace

Admission::Admission(const ServerConfig& config)
    : m_config(config), m_max_id_bytes(archive::max_job_id_bytes(config.archive_dir)) {
  m_id_limit_why = "the archive file \".<job_id>.h5.tmp\" must fit the archive folder's longest file name, " +
                   std::to_string(m_max_id_bytes + archive::file_name_overhead_bytes) + " bytes";
  if (config.max_string_bytes < m_max_id_bytes) {
    m_max_id_bytes = config.max_string_bytes;
    m_id_limit_why = "this server's max_string_bytes";
  }
}

Verdict Admission::check(const msg::JobRequest& request, const std::string& writer,
                         const std::function<bool(const std::string&)>& known) {
  const std::string_view id_view = msg::text(request.job_id);
  const std::string id(id_view);
  if (id.size() > m_max_id_bytes) {
    // Every request is answered. The archive's file names (".<id>.h5.tmp" the longest) must fit
    // the folder's NAME_MAX; an id beyond max_string_bytes is answered but its status not held
    // for the retention (a flood of huge keys must not fill the memory).
    Verdict rejected = reject(id, "job_id: " + std::to_string(id.size()) + " bytes, at most " +
                                      std::to_string(m_max_id_bytes) + " (" + m_id_limit_why + ")");
    rejected.keep = id.size() <= m_config.max_string_bytes;
    return rejected;
  }
  if (id.empty()) return reject(id, "job_id: empty; choose a unique id (winnow submit picks a UUID)");
  if (!valid_id_chars(id)) {
    return reject(id, "job_id = \"" + shown(id) + "\": use letters, digits, '-', '_' and '.', not starting with '.'");
  }
  if (m_waiting.contains(id) || known(id)) return verdict(Verdict::Kind::ignore, id);
  const std::pair<const char*, std::string_view> strings[] = {
      {"owner", msg::text(request.owner)},
      {"preset", msg::text(request.preset)},
      {"crop_set_id", msg::text(request.crop_set_id)},
      {"crop.grain_radius_spread", request.crop.grain_radius_spread ? msg::text(request.crop.grain_radius_spread) : ""},
      {"settings.lateral", request.settings.lateral ? msg::text(request.settings.lateral) : ""},
      {"settings.bar_shape", request.settings.bar_shape ? msg::text(request.settings.bar_shape) : ""},
      {"settings.normal_model", request.settings.normal_model ? msg::text(request.settings.normal_model) : ""},
      {"settings.damping_model", request.settings.damping_model ? msg::text(request.settings.damping_model) : ""},
      {"settings.fill_method", request.settings.fill_method ? msg::text(request.settings.fill_method) : ""},
  };
  for (const auto& [field, value] : strings) {
    if (value.size() > m_config.max_string_bytes) {
      return reject(id, std::string(field) + ": " + std::to_string(value.size()) + " bytes, at most " +
                            std::to_string(m_config.max_string_bytes));
    }
    if (auto problem = utf8_problem(field, value)) return reject(id, std::move(*problem));
  }
  if (m_config.owner_from_identity) {
    // Rejected rather than overwritten: a client that names another owner is told so at once.
    if (writer.empty()) {
      return reject(id, "owner: the request's writer has no identity; with owner_from_identity a request must come "
                        "from a client in its partition " + std::string(msg::owner_partition_prefix) +
                        "<name> (winnow --identity, README \"Security\")");
    }
    const std::string_view owner = msg::text(request.owner);
    if (!owner.empty() && owner != writer) {
      return reject(id, "owner = \"" + shown(owner) + "\": not the identity of the request's writer, \"" + shown(writer) +
                            "\" (owner_from_identity: a client submits as itself)");
    }
  }
  // Before the request becomes JSON: a sequence of 10⁶ times is refused without copying it.
  if (request.settings.snapshot_times_s && request.settings.snapshot_times_s->_length > m_config.max_snapshots) {
    return reject(id, "settings.snapshot_times_s: " + std::to_string(request.settings.snapshot_times_s->_length) +
                          " snapshots, at most " + std::to_string(m_config.max_snapshots) +
                          " (this server's max_snapshots)");
  }
  nlohmann::json request_json = msg::to_json(request);
  if (m_config.owner_from_identity) request_json["owner"] = writer;
  const std::string set_id = request_json.value("crop_set_id", std::string());
  if (!set_id.empty() && !m_crop_sets.contains(set_id)) {
    // The set and the request travel on different topics: give the set a moment to arrive.
    m_waiting[id] = Waiting{std::move(request_json), Clock::now() + from_seconds(m_config.crop_set_wait_s)};
    return verdict(Verdict::Kind::wait, id);
  }
  return resolve(id, request_json);
}

std::vector<Verdict> Admission::check_waiting(bool expired_only) {
  std::vector<std::pair<std::string, nlohmann::json>> ready;
  const auto now = Clock::now();
  for (auto it = m_waiting.begin(); it != m_waiting.end();) {
    const bool known = m_crop_sets.contains(it->second.request.value("crop_set_id", std::string()));
    if ((!expired_only && known) || now >= it->second.deadline) {
      ready.emplace_back(it->first, std::move(it->second.request));
      it = m_waiting.erase(it);
    } else {
      ++it;
    }
  }
  std::vector<Verdict> verdicts;
  for (const auto& [id, request] : ready) verdicts.push_back(resolve(id, request));
  return verdicts;
}

Verdict Admission::resolve(const std::string& id, const nlohmann::json& request) const {
  Resolution resolution;
  try {
    resolution = resolve_request(request, m_crop_sets, m_config);
  } catch (const std::exception& e) {
    // A request that breaks the resolution is that request's problem (README "Service", step 2).
    return reject(id, "server error while resolving the request: " + shown(e.what(), 300));
  }
  if (!resolution.errors.empty()) return reject(id, join(resolution.errors));
  Verdict admitted = verdict(Verdict::Kind::admit, id);
  admitted.request = request;
  // The server's copy of the request names the preset the job runs on, also when it came from the
  // crop set (the journal, the archive and the acceptance note say it).
  if (!resolution.preset_from.empty()) admitted.request["preset"] = resolution.preset;
  admitted.config = std::move(resolution.experiment);
  return admitted;
}

std::optional<std::string> Admission::queue_full(std::size_t queued, bool elected) const {
  if (queued < m_config.max_queue) return std::nullopt;
  return "server " + m_config.server_id + " queue is full (" + std::to_string(m_config.max_queue) +
         (elected ? " jobs); submit later" : " jobs); submit later or to another server");
}

std::optional<std::pair<std::string, nlohmann::json>> Admission::store_crop_set(const msg::CropParameterSet& set,
                                                                               std::string& problem) {
  const std::string_view id = msg::text(set.set_id);
  if (id.empty()) {
    problem = "set_id: empty; expected a name";
    return std::nullopt;
  }
  const std::pair<const char*, std::string_view> strings[] = {
      {"set_id", id},
      {"preset", msg::text(set.preset)},
      {"description", msg::text(set.description)},
      {"crop.grain_radius_spread", set.crop.grain_radius_spread ? msg::text(set.crop.grain_radius_spread) : ""},
  };
  for (const auto& [field, value] : strings) {
    // A description is only kept shorter; the other strings are names and must fit.
    if (value.size() > m_config.max_string_bytes && std::string_view(field) != "description") {
      problem = std::string(field) + ": " + std::to_string(value.size()) + " bytes, at most " +
                std::to_string(m_config.max_string_bytes);
      return std::nullopt;
    }
    if (auto bad = utf8_problem(field, value)) {
      problem = std::move(*bad);
      return std::nullopt;
    }
  }
  nlohmann::json value{{"preset", std::string(msg::text(set.preset))},
                       {"description", std::string(utf8_prefix(msg::text(set.description), m_config.max_string_bytes))},
                       {"crop", msg::to_json(set.crop)}};
  m_crop_sets[std::string(id)] = value;
  return std::pair{std::string(id), std::move(value)};
}

std::vector<std::string> Admission::crop_set_names() const {
  std::vector<std::string> names;
  for (const auto& [name, set] : m_crop_sets) names.push_back(name);
  return names;
}

}  // namespace winnow::server
