#include "server/daemon/controller_events.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <optional>
#include <utility>

namespace drc::daemon {

// One buffered event, already formatted for the wire.
struct BufferedEvent {
  std::uint64_t sequence = 0;
  std::string text;
  bool starts_over = false;  // a reset: what came before it is discarded
};

// One controller's buffer. Sequences count every event ever appended, so a
// reader's cursor says what it has sent even after evictions.
struct ControllerEventHub::Channel {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<BufferedEvent> events;
  std::uint64_t next_sequence = 0;
  // Events before this one were discarded by a reset, not evicted: a
  // reader behind it skips them silently (the reset starts over anyway).
  std::uint64_t start_sequence = 0;
  std::size_t bytes = 0;
  bool deleted = false;
};

struct ControllerEventHub::Counters {
  std::atomic<int> open_streams{0};
  std::atomic<std::size_t> buffered_bytes{0};
};

std::string FormatServerSentEvent(const std::string& name, const nlohmann::json& data, std::int64_t event_id) {
  std::string text = "event: " + name + "\n";
  if (event_id >= 0) text += "id: " + std::to_string(event_id) + "\n";
  // DumpJson writes one line (no raw newline can occur inside JSON text).
  text += "data: " + http::DumpJson(data) + "\n\n";
  return text;
}

class ControllerEventHub::Stream final : public http::ResponseStream {
 public:
  Stream(std::shared_ptr<Channel> channel, std::shared_ptr<Counters> counters, std::string snapshot_text,
         std::chrono::milliseconds keepalive)
      : channel_(std::move(channel)),
        counters_(std::move(counters)),
        pending_(std::move(snapshot_text)),
        keepalive_(keepalive),
        last_sent_(std::chrono::steady_clock::now()) {
    // Replay from the oldest step after the last reset: the snapshot
    // already shows the controller after it.
    std::lock_guard lock(channel_->mutex);
    cursor_ = channel_->start_sequence;
    if (!channel_->events.empty() && channel_->events.front().sequence == cursor_ &&
        channel_->events.front().starts_over) {
      ++cursor_;
    }
  }

  ~Stream() override { Close(); }

  std::optional<std::string> Next(std::chrono::milliseconds wait) override {
    if (!pending_.empty()) return Sent(std::exchange(pending_, {}));
    if (finished_) return std::nullopt;
    std::unique_lock lock(channel_->mutex);
    channel_->changed.wait_for(lock, wait, [&] { return cursor_ < channel_->next_sequence || channel_->deleted; });
    std::string text;
    const std::uint64_t first = channel_->events.empty() ? channel_->next_sequence : channel_->events.front().sequence;
    if (cursor_ < first) {
      cursor_ = std::max(cursor_, channel_->start_sequence);
      if (cursor_ < first) {
        text += FormatServerSentEvent("dropped", {{"missed", first - cursor_}});
        cursor_ = first;
      }
    }
    // Up to the newest event; a long backlog goes out in ~256 KiB pieces.
    constexpr std::size_t kPieceBytes = std::size_t{256} << 10;
    for (const BufferedEvent& event : channel_->events) {
      if (event.sequence < cursor_) continue;
      if (text.size() >= kPieceBytes) break;
      text += event.text;
      cursor_ = event.sequence + 1;
    }
    if (channel_->deleted && cursor_ >= channel_->next_sequence) finished_ = true;
    lock.unlock();
    if (!text.empty()) return Sent(std::move(text));
    if (finished_) return std::nullopt;
    if (std::chrono::steady_clock::now() - last_sent_ >= keepalive_) return Sent(": keepalive\n\n");
    return std::string();
  }

  void Close() override {
    if (!closed_.exchange(true)) counters_->open_streams.fetch_sub(1);
  }

 private:
  std::string Sent(std::string text) {
    last_sent_ = std::chrono::steady_clock::now();
    return text;
  }

  std::shared_ptr<Channel> channel_;
  std::shared_ptr<Counters> counters_;
  std::string pending_;
  const std::chrono::milliseconds keepalive_;
  std::chrono::steady_clock::time_point last_sent_;
  std::uint64_t cursor_ = 0;
  bool finished_ = false;
  std::atomic<bool> closed_{false};
};

ControllerEventHub::ControllerEventHub(ControllerEventHubOptions options)
    : options_(options), counters_(std::make_shared<Counters>()) {}

ControllerEventHub::~ControllerEventHub() = default;

std::shared_ptr<ControllerEventHub::Channel> ControllerEventHub::ChannelFor(const std::string& id, bool create) {
  std::lock_guard lock(channels_mutex_);
  auto found = channels_.find(id);
  if (found != channels_.end()) return found->second;
  if (!create) return nullptr;
  auto channel = std::make_shared<Channel>();
  channels_.emplace(id, channel);
  return channel;
}

void ControllerEventHub::Append(const std::string& id, std::string name, const nlohmann::json& data,
                                std::int64_t event_id, bool starts_over) {
  std::string text = FormatServerSentEvent(name, data, event_id);
  std::shared_ptr<Channel> channel = ChannelFor(id, true);
  {
    std::lock_guard lock(channel->mutex);
    if (channel->deleted) return;
    auto evict_oldest = [&] {
      channel->bytes -= channel->events.front().text.size();
      counters_->buffered_bytes.fetch_sub(channel->events.front().text.size());
      channel->events.pop_front();
    };
    if (starts_over) {
      while (!channel->events.empty()) evict_oldest();
      channel->start_sequence = channel->next_sequence;
    }
    channel->bytes += text.size();
    counters_->buffered_bytes.fetch_add(text.size());
    channel->events.push_back({channel->next_sequence++, std::move(text), starts_over});
    while (channel->events.size() > 1 &&
           (channel->events.size() > static_cast<std::size_t>(std::max(1, options_.buffered_events)) ||
            channel->bytes > options_.buffered_bytes_per_controller ||
            counters_->buffered_bytes.load() > options_.buffered_bytes_total)) {
      evict_oldest();
    }
  }
  channel->changed.notify_all();
}

void ControllerEventHub::PublishStep(const std::string& id, const nlohmann::json& measured_state,
                                     const nlohmann::json& step) {
  nlohmann::json data = step;
  data["x"] = measured_state;
  Append(id, "step", data, step.value("step", std::int64_t{-1}), false);
}

void ControllerEventHub::PublishReset(const std::string& id, const nlohmann::json& controller) {
  Append(id, "reset", controller, -1, true);
}

void ControllerEventHub::PublishDeleted(const std::string& id) {
  std::shared_ptr<Channel> channel;
  {
    std::lock_guard lock(channels_mutex_);
    auto found = channels_.find(id);
    if (found == channels_.end()) return;  // nobody watched it and no event is buffered
    channel = found->second;
    channels_.erase(found);
  }
  {
    std::lock_guard lock(channel->mutex);
    for (const BufferedEvent& event : channel->events) counters_->buffered_bytes.fetch_sub(event.text.size());
    // Keep nothing but the last word: readers still behind skip to it.
    channel->events.clear();
    channel->bytes = 0;
    std::string text = FormatServerSentEvent("deleted", {{"id", id}});
    channel->start_sequence = channel->next_sequence;
    channel->events.push_back({channel->next_sequence++, std::move(text), false});
    channel->deleted = true;
  }
  channel->changed.notify_all();
}

StatusOr<std::shared_ptr<http::ResponseStream>> ControllerEventHub::Open(const std::string& id,
                                                                         nlohmann::json snapshot) {
  const int limit = std::max(1, options_.max_streams);
  int open = counters_->open_streams.load();
  do {
    if (open >= limit) {
      return Status(StatusCode::kResourceExhausted,
                    std::to_string(limit) + " event streams are open, the most this daemon serves at once");
    }
  } while (!counters_->open_streams.compare_exchange_weak(open, open + 1));
  std::shared_ptr<Channel> channel = ChannelFor(id, true);
  return std::shared_ptr<http::ResponseStream>(std::make_shared<Stream>(
      std::move(channel), counters_, FormatServerSentEvent("controller", snapshot), options_.keepalive));
}

int ControllerEventHub::open_streams() const { return counters_->open_streams.load(); }

std::size_t ControllerEventHub::buffered_bytes() const { return counters_->buffered_bytes.load(); }

}  // namespace drc::daemon
