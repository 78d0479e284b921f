#pragma once
// A sensor that `scanforge run` may open after boot: open(uri) opens the source the URI names
// (open_source, wrapped to reconnect when live) and may be called again after a failure. Until
// it succeeds every other call says "not open". The Appliance boots into ERROR without a sensor
// and retries open() (ApplianceDevices::open_at_boot), instead of exiting into a restart loop.
#include <memory>
#include <string>

#include "firmware/sources.hpp"
#include "hal/depth_sensor.hpp"
#include "hal/reconnecting_sensor.hpp"

namespace sf::fw::app {

class OpenLaterSensor final : public hal::DepthSensor {
 public:
  OpenLaterSensor(SourceOptions options, hal::ReconnectPolicy live_policy)
      : options_(options), live_policy_(live_policy) {}

  // The source's own error when it cannot be opened (again later: nothing is kept).
  Status open(std::string_view uri) override;
  bool is_open() const { return inner_ != nullptr; }

  Status enumerate(std::vector<hal::SensorInfo>& out) override;
  Status list_modes(std::vector<hal::DepthMode>& out) const override;
  Status select_mode(const hal::DepthMode& mode) override;
  hal::DepthMode mode() const override { return inner_ ? inner_->mode() : hal::DepthMode{}; }
  Status start() override;
  Status stop() override;
  Status read(hal::DepthFrame& slot) override;
  Status read_for(hal::DepthFrame& slot, int timeout_ms) override;
  Status intrinsics(pipe::Intrinsics& out) const override;
  Status list_color_modes(std::vector<hal::DepthMode>& out) const override;
  Status select_color_mode(const hal::DepthMode& mode) override;
  Status color_intrinsics(pipe::Intrinsics& out) const override;
  Status set_depth_to_color_registration(bool on) override;
  hal::SensorCounters counters() const override { return inner_ ? inner_->counters() : hal::SensorCounters{}; }
  std::uint64_t stream_length() const override { return inner_ ? inner_->stream_length() : 0; }

 private:
  Status not_open() const;

  SourceOptions options_;
  hal::ReconnectPolicy live_policy_;
  std::string uri_;
  std::unique_ptr<hal::DepthSensor> inner_;
};

}  // namespace sf::fw::app
