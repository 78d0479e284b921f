#pragma once
// What the appliance's threads hand each other through their SpscQueues: fixed-size values,
// so that a push never allocates.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace sf::fw::app {

template <std::size_t N>
struct FixedText {
  std::array<char, N> bytes{};
  std::size_t size = 0;
  // Cut at N bytes.
  void set(std::string_view text) {
    size = std::min(text.size(), N);
    std::copy_n(text.data(), size, bytes.data());
  }
  std::string_view view() const { return {bytes.data(), size}; }
  bool empty() const { return size == 0; }
};

// I/O thread -> pipeline: an accepted START, STOP or EXPORT, or a rejected command to report.
struct RemoteCommand {
  bool accepted = false;
  std::int8_t command = 0;  // scanforge::command_t::START, STOP, EXPORT
  FixedText<200> note;      // rejected: the line that was logged
};

// Pipeline -> export worker.
enum class ExportRequest : std::uint8_t {
  finalize,       // extract the mesh of the model (the pipeline leaves the volume alone meanwhile)
  write_pending,  // write every scan that waits for export
};

// Export worker -> pipeline.
struct ExportResult {
  enum class Kind : std::uint8_t { finalized, finalized_empty, exported, export_failed } kind = Kind::finalized;
  int pending = 0;         // scans that still wait for export after this
  int scans_written = 0;   // exported: scans whose every format was written by this request
  FixedText<200> message;  // export_failed: why; finalized: the mesh's size
};

}  // namespace sf::fw::app
