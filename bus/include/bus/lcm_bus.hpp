#pragma once
// The appliance's and scanmon's LCM connection: a thin owner of one lcm::LCM. Not thread-safe:
// one thread (the appliance's I/O thread, scanmon's main loop) does all of it.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <scanforge/command_t.hpp>
#include <scanforge/mesh_chunk_t.hpp>
#include <scanforge/preview_t.hpp>
#include <scanforge/status_t.hpp>

#include "base/status.hpp"

namespace sf::bus {

class LcmBus {
 public:
  LcmBus();
  ~LcmBus();
  // url: an LCM provider URL ("udpm://239.255.76.67:7667?ttl=0", "memq://"); empty: LCM's
  // default (LCM_DEFAULT_URL, else udpm). io_error naming the URL when LCM cannot start.
  Status open(const std::string& url);
  bool is_open() const;

  // io_error naming the channel when LCM refuses (the message is then lost, never queued).
  Status publish(const scanforge::status_t& message);
  Status publish(const scanforge::preview_t& message);
  Status publish(const scanforge::mesh_chunk_t& message);
  Status publish(const scanforge::command_t& message);

  // Raw subscription: every message on channel, undecoded (decode with messages.hpp). The
  // receive buffer is LCM's, valid during the call only.
  using RawHandler =
      std::function<void(const std::string& channel, const void* data, std::size_t size, std::int64_t recv_utime)>;
  Status subscribe(const std::string& channel_regex, RawHandler handler);

  // Dispatches what has arrived, waiting at most timeout_ms (0: just look). ok when something
  // was handled, timeout when nothing came, io_error when LCM failed.
  Status handle(int timeout_ms);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Wall clock in microseconds since the Unix epoch: messages' utime.
std::int64_t wall_utime();

}  // namespace sf::bus
