#include "server/http/request_log.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <utility>

#include <nlohmann/json.hpp>

#include "server/http/http_types.h"

namespace drc::http {

std::string CurrentLogTimestamp() {
  using std::chrono::system_clock;
  const system_clock::time_point now = system_clock::now();
  const std::time_t seconds = system_clock::to_time_t(now);
  const auto milliseconds =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buffer[96];  // room for any int the format could print
  std::snprintf(buffer, sizeof(buffer), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(milliseconds));
  return buffer;
}

std::string FormatRequestLogLine(const RequestLogEntry& entry) {
  // Insertion order keeps the line readable: time, id, what, outcome.
  nlohmann::ordered_json line;
  line["ts"] = entry.timestamp.empty() ? CurrentLogTimestamp() : entry.timestamp;
  line["request_id"] = entry.request_id;
  line["method"] = entry.method;
  line["route"] = entry.route;
  line["status"] = entry.status;
  line["duration_ms"] = std::round(entry.duration_ms * 1000.0) / 1000.0;
  if (entry.owner_fingerprint) line["owner"] = *entry.owner_fingerprint;
  if (!entry.remote_address.empty()) line["remote"] = entry.remote_address;
  line["request_bytes"] = entry.request_bytes;
  line["response_bytes"] = entry.response_bytes;
  if (entry.error) line["error"] = *entry.error;
  return line.dump(-1, ' ', /*ensure_ascii=*/false, nlohmann::ordered_json::error_handler_t::replace);
}

void WriteLogLineToStderr(std::string_view line) {
  std::string with_newline(line);
  with_newline += '\n';
  std::fwrite(with_newline.data(), 1, with_newline.size(), stderr);
}

RequestLogger::RequestLogger(LogSink sink)
    : sink_(sink ? std::move(sink) : LogSink(WriteLogLineToStderr)) {}

void RequestLogger::Log(const RequestLogEntry& entry) {
  try {
    std::string line = FormatRequestLogLine(entry);
    std::lock_guard lock(mutex_);
    sink_(line);
  } catch (...) {
    // Deliberately ignored: see the header.
  }
}

}  // namespace drc::http
