#pragma once
// The run report (--stats JSON, CONTRACTS.md) and the per-stage timing it summarises.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/depth_sensor.hpp"
#include "pipeline/pipeline.hpp"

namespace sf::fw {

struct TimingSummary {
  double median = 0, p99 = 0, max = 0;
};
// Nearest-rank percentiles; an empty series gives zeros.
TimingSummary summarise(std::vector<double> samples_ms);

class RunRecorder {
 public:
  // Reserves room for the expected number of frames so that recording stays allocation-free.
  void reserve(std::size_t frames);
  void record(const pipe::FrameResult& frame);
  void set_dropped(std::size_t dropped) { dropped_ = dropped; }  // frames the capture ring dropped

  std::size_t frames() const { return total_ms_.size(); }
  std::size_t tracked() const { return tracked_; }
  std::size_t lost() const { return frames() - tracked_; }
  std::size_t dropped() const { return dropped_; }
  TimingSummary frame_ms() const { return summarise(total_ms_); }
  TimingSummary stage_ms(const std::string& stage) const;

 private:
  std::vector<double> total_ms_, preprocess_ms_, track_ms_, integrate_ms_, raycast_ms_;
  std::size_t tracked_ = 0;
  std::size_t dropped_ = 0;
};

struct RunFacts {
  std::uint64_t allocations_after_init = 0;
  double peak_rss_mib = 0;
  const char* kernels = "float-ref";
  bool partial = false;        // the run failed; its outputs are NAME.partial.EXT
  hal::SensorCounters sensor;  // reconnects and corrupt frames dropped by a live source
};

// The report as JSON text (keys as in CONTRACTS.md, plus extras).
std::string run_report_json(const RunRecorder& recorder, const pipe::Pipeline& pipeline, const RunFacts& facts);

// Peak resident set of this process, in MiB.
double peak_rss_mib();

}  // namespace sf::fw
