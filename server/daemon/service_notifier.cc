#include "server/daemon/service_notifier.h"

#include <string.h>  // strerrordesc_np (GNU)
#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cstdlib>

namespace drc::daemon {
namespace {

std::string Notification(std::string_view assignment, std::string_view status) {
  std::string line(status);
  std::replace(line.begin(), line.end(), '\n', ' ');
  return std::string(assignment) + "\nSTATUS=" + line;
}

// strerrordesc_np returns a constant table entry (no locale, no shared
// buffer), so this is safe next to the HTTP threads, unlike strerror.
std::string ErrnoDescription(int error) {
  const char* text = ::strerrordesc_np(error);
  return text != nullptr ? std::string(text) : "errno " + std::to_string(error);
}

}  // namespace

std::string ReadyNotification(std::string_view status) { return Notification("READY=1", status); }

std::string StoppingNotification(std::string_view status) { return Notification("STOPPING=1", status); }

StatusOr<NotifyOutcome> NotifyServiceManager(const std::string& notification) {
  // 0: keep NOTIFY_SOCKET, so that STOPPING=1 can follow READY=1.
  const int sent = ::sd_notify(0, notification.c_str());
  if (sent > 0) return NotifyOutcome::kSent;
  if (sent == 0) return NotifyOutcome::kNoServiceManager;
  const char* socket = std::getenv("NOTIFY_SOCKET");
  return Status(StatusCode::kUnavailable, "sd_notify to NOTIFY_SOCKET=" + std::string(socket ? socket : "") +
                                              " failed: " + ErrnoDescription(-sent));
}

void NotifyServiceManagerOrLog(const std::string& notification, const std::function<void(const std::string&)>& log) {
  const StatusOr<NotifyOutcome> outcome = NotifyServiceManager(notification);
  if (outcome.ok()) return;
  const std::string first_assignment = notification.substr(0, notification.find('\n'));
  log("drcd: cannot tell the service manager " + first_assignment + ": " + outcome.status().message() +
      " (drcd carries on)");
}

}  // namespace drc::daemon
