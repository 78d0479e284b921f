// LcmBus: one lcm::LCM, typed publishers encoding into one reused buffer, raw subscribers.
#include "bus/lcm_bus.hpp"

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <vector>

#include "bus/channels.hpp"

namespace sf::bus {

namespace {

// lcm-gen's encode reads size/mac_size elements from the vector: a mismatch would read past it.
Status check_encodable(const scanforge::mesh_chunk_t& m) {
  if (m.size < 0 || static_cast<std::size_t>(m.size) != m.data.size()) {
    return {StatusCode::invalid_argument, std::string(kMeshChannel) + ": chunk size " + std::to_string(m.size) +
                                              " but " + std::to_string(m.data.size()) + " bytes of data"};
  }
  return Status::ok();
}
Status check_encodable(const scanforge::command_t& m) {
  if (m.mac_size < 0 || static_cast<std::size_t>(m.mac_size) != m.mac.size()) {
    return {StatusCode::invalid_argument, std::string(kCommandChannel) + ": mac_size " + std::to_string(m.mac_size) +
                                              " but " + std::to_string(m.mac.size()) + " bytes of mac"};
  }
  return Status::ok();
}
Status check_encodable(const scanforge::status_t&) { return Status::ok(); }
Status check_encodable(const scanforge::preview_t&) { return Status::ok(); }

}  // namespace

struct LcmBus::Impl {
  // One per subscribe(): LCM calls on_message with the receive buffer. A plain function with a
  // context, not LCM's member-function subscribe: GCC 12's -fsanitize=vptr miscompiles that
  // template's pointer-to-member call (the handler is called through a null object).
  struct Subscriber {
    RawHandler handler;
    static void on_message(const lcm::ReceiveBuffer* buffer, const std::string& channel, Subscriber* self) {
      self->handler(channel, buffer->data, buffer->data_size, buffer->recv_utime);
    }
  };

  std::string url;
  std::unique_ptr<lcm::LCM> lcm;
  std::vector<std::unique_ptr<Subscriber>> subscribers;
  std::vector<std::uint8_t> encoded;  // grows to the largest message sent, then is reused

  template <typename Message>
  Status publish(const char* channel, const Message& message) {
    if (!lcm) return {StatusCode::not_started, std::string(channel) + ": the LCM bus is not open"};
    if (Status s = check_encodable(message); !s) return s;
    const int size = message.getEncodedSize();
    if (encoded.size() < static_cast<std::size_t>(size)) encoded.resize(static_cast<std::size_t>(size));
    if (message.encode(encoded.data(), 0, size) != size) {
      return {StatusCode::invalid_argument, std::string(channel) + ": the message cannot be encoded"};
    }
    if (lcm->publish(channel, encoded.data(), static_cast<unsigned>(size)) != 0) {
      return {StatusCode::io_error, std::string(channel) + ": LCM refused to publish on " + url};
    }
    return Status::ok();
  }
};

LcmBus::LcmBus() : impl_(std::make_unique<Impl>()) {}
LcmBus::~LcmBus() {
  // Subscriptions first, while their handlers are alive; ~LCM frees LCM's side of them.
  impl_->lcm.reset();
}

Status LcmBus::open(const std::string& url) {
  impl_->lcm.reset();
  impl_->subscribers.clear();
  impl_->url = url.empty() ? "LCM's default URL" : url;
  auto lcm = std::make_unique<lcm::LCM>(url);
  if (!lcm->good()) return {StatusCode::io_error, "LCM cannot start on " + impl_->url};
  impl_->lcm = std::move(lcm);
  return Status::ok();
}

bool LcmBus::is_open() const { return impl_->lcm != nullptr; }

Status LcmBus::publish(const scanforge::status_t& message) { return impl_->publish(kStatusChannel, message); }
Status LcmBus::publish(const scanforge::preview_t& message) { return impl_->publish(kPreviewChannel, message); }
Status LcmBus::publish(const scanforge::mesh_chunk_t& message) { return impl_->publish(kMeshChannel, message); }
Status LcmBus::publish(const scanforge::command_t& message) { return impl_->publish(kCommandChannel, message); }

Status LcmBus::subscribe(const std::string& channel_regex, RawHandler handler) {
  if (!impl_->lcm) return {StatusCode::not_started, channel_regex + ": the LCM bus is not open"};
  if (!handler) return {StatusCode::invalid_argument, channel_regex + ": no handler"};
  auto subscriber = std::make_unique<Impl::Subscriber>(Impl::Subscriber{std::move(handler)});
  if (impl_->lcm->subscribeFunction(channel_regex, &Impl::Subscriber::on_message, subscriber.get()) == nullptr) {
    return {StatusCode::io_error, channel_regex + ": LCM refused the subscription on " + impl_->url};
  }
  impl_->subscribers.push_back(std::move(subscriber));
  return Status::ok();
}

Status LcmBus::handle(int timeout_ms) {
  if (!impl_->lcm) return {StatusCode::not_started, "the LCM bus is not open"};
  const int handled = impl_->lcm->handleTimeout(timeout_ms < 0 ? 0 : timeout_ms);
  if (handled > 0) return Status::ok();
  if (handled == 0) return {StatusCode::timeout, "nothing arrived within " + std::to_string(timeout_ms) + " ms"};
  return {StatusCode::io_error, "LCM failed while receiving on " + impl_->url};
}

std::int64_t wall_utime() {
  const auto since_epoch = std::chrono::system_clock::now().time_since_epoch();
  return std::chrono::duration_cast<std::chrono::microseconds>(since_epoch).count();
}

}  // namespace sf::bus
