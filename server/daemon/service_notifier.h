#pragma once

// drcd's side of systemd's readiness protocol (Type=notify, sd_notify(3)).
// The service manager counts drcd as started once its HTTP port listens, so
// `systemctl start drcd` and the units ordered after drcd.service wait for a
// drcd that answers, not for a process that may still be opening its store;
// and as stopping once SIGTERM or SIGINT arrived, so `systemctl status`
// says so while the workers finish within the shutdown grace period.
// sd_notify does nothing without NOTIFY_SOCKET, so drcd notifies wherever
// it runs: outside systemd a notification costs one getenv.

#include <functional>
#include <string>
#include <string_view>

#include "common/status.h"

namespace drc::daemon {

/// Whether a notification reached a service manager.
enum class NotifyOutcome {
  kSent,              ///< NOTIFY_SOCKET named a socket and the datagram went out.
  kNoServiceManager,  ///< NOTIFY_SOCKET is unset: no service manager listens (nothing was done).
};

/// "READY=1\nSTATUS=<status>": drcd serves. `status` becomes one line (each
/// newline a space), since a newline would end the STATUS assignment and
/// start another.
std::string ReadyNotification(std::string_view status);

/// "STOPPING=1\nSTATUS=<status>": drcd began shutting down; `status` as in
/// ReadyNotification.
std::string StoppingNotification(std::string_view status);

/// Sends `notification` (newline-separated VARIABLE=value assignments, as
/// sd_notify(3) takes them) to the socket that NOTIFY_SOCKET names, from
/// the calling process (the unit's main process for NotifyAccess=main).
/// NOTIFY_SOCKET stays set for later notifications. Returns kUnavailable
/// with the errno text when NOTIFY_SOCKET is set but nothing could be sent
/// (no socket at that path, an invalid address, a full queue). Reads the
/// environment: not safe against a concurrent setenv.
StatusOr<NotifyOutcome> NotifyServiceManager(const std::string& notification);

/// NotifyServiceManager with its failure given to `log` as one line ("drcd:
/// cannot tell the service manager READY=1: ...") instead of returned: drcd serves
/// whether or not systemd heard (a start that systemd never hears of ends in
/// its TimeoutStartSec, which reports the failure its own way).
void NotifyServiceManagerOrLog(const std::string& notification, const std::function<void(const std::string&)>& log);

}  // namespace drc::daemon
