#pragma once

// `drc --server URL`: the same requests as the local commands, sent to a
// drcd instead of solved in-process, with the daemon's problem answers read
// back into the Status the local run would have printed.

#include <string>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace drc::http_client {

/// The Status a drcd problem+json answer stands for: its `type` gives the
/// code (invalid-argument and malformed-json: kInvalidArgument,
/// resource-limit and payload-too-large: kResourceExhausted, not-found:
/// kNotFound, overloaded and unavailable: kUnavailable, deadline-exceeded:
/// kDeadlineExceeded, anything else kInternal), `detail` the message and
/// `field` the field. A 401 (unauthorized) is kUnauthenticated with the
/// message "set DRC_TOKEN to a token of the daemon's --tokens file", the
/// one thing a client can do about it. A body that is not a problem gives
/// kInternal naming the HTTP status.
Status StatusFromProblem(int http_status, const std::string& body);

/// POSTs `request` to `base_url` + "/v1/" + `operation` (`base_url` like
/// "http://127.0.0.1:8080", no path) with the bearer token in the
/// DRC_TOKEN environment variable, if set, and returns the response JSON of
/// a 2xx, or the answer's Status. Fails with kInvalidArgument at "--server"
/// for a URL that is not http://HOST[:PORT], kUnavailable when the daemon
/// cannot be reached. Waits at most `timeout_s` seconds.
StatusOr<nlohmann::json> PostToServer(const std::string& base_url, const std::string& operation,
                                      const nlohmann::json& request, int timeout_s = 600);

/// DELETEs `base_url` + "/v1/" + `resource` ("controllers/c-7f3a9e") with the
/// same token, URL check and failures as PostToServer; ok on a 2xx.
Status DeleteOnServer(const std::string& base_url, const std::string& resource, int timeout_s = 60);

}  // namespace drc::http_client
