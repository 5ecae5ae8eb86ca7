// SPDX-License-Identifier: MIT
#include "job_filter.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <ctime>
#include <regex>

namespace winnow::client {

bool JobFilter::matches_status(const nlohmann::json& s) const {
  const std::int64_t updated = s.contains("updated_unix_ns") && s["updated_unix_ns"].is_number_integer()
                                   ? s["updated_unix_ns"].get<std::int64_t>()
                                   : 0;
  return matches(s.value("state", ""), s.contains("owner") && s["owner"].is_string() ? s["owner"].get<std::string>() : "",
                 updated);
}

bool JobFilter::matches(const std::string& job_state, const std::string& job_owner, std::int64_t at_ns) const {
  if (!state.empty() && job_state != state) return false;
  if (!owner.empty() && job_owner != owner) return false;
  if (since_ns && at_ns < *since_ns) return false;
  return true;
}

std::optional<std::int64_t> parse_utc(const std::string& text) {
  static const std::regex form(R"(^(\d{4})-(\d{2})-(\d{2})(?:[T ](\d{2}):(\d{2})(?::(\d{2})(\.\d{1,9})?)?)?Z?$)");
  std::smatch m;
  if (!std::regex_match(text, m, form)) return std::nullopt;
  auto field = [&](int i) { return m[i].matched ? std::stoi(m[i].str()) : 0; };
  const int mo = field(2), d = field(3), h = field(4), mi = field(5), sec = field(6);
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || sec > 60) return std::nullopt;
  std::tm tm{};
  tm.tm_year = field(1) - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = sec;
  const std::int64_t fraction_ns = m[7].matched ? std::llround(std::stod(m[7].str()) * 1e9) : 0;
  return static_cast<std::int64_t>(timegm(&tm)) * 1'000'000'000LL + fraction_ns;
}

std::optional<std::int64_t> parse_since(const std::string& text, std::int64_t now_ns, std::string& error) {
  error = "--since " + text + ": expected an age (30s, 10min, 2h, 3d) or a UTC time (2026-12-15T09:00:00Z, 2026-12-15)";
  if (auto t = parse_utc(text)) return t;
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [rest, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || rest == begin || !(value >= 0.0) || !std::isfinite(value)) return std::nullopt;
  const std::string unit(rest, end);
  double seconds = 0.0;
  if (unit == "s") {
    seconds = value;
  } else if (unit == "min" || unit == "m") {
    seconds = 60.0 * value;
  } else if (unit == "h") {
    seconds = 3600.0 * value;
  } else if (unit == "d") {
    seconds = 86400.0 * value;
  } else {
    return std::nullopt;
  }
  if (seconds > 1e11) return std::nullopt;  // over 3000 years: a typo
  error.clear();
  return now_ns - static_cast<std::int64_t>(seconds * 1e9);
}

}  // namespace winnow::client
