#include "firmware/run_report.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include <sys/resource.h>
#include <nlohmann/json.hpp>

namespace sf::fw {
namespace {

// The double whose shortest decimal is the float's: 0.02f goes into the JSON as 0.02, not as
// 0.019999999552965164.
double as_decimal(float value) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  double out = value;
  if (ec == std::errc{}) std::from_chars(text, end, out);  // from_chars, unlike strtod, ignores the locale
  return out;
}

}  // namespace

TimingSummary summarise(std::vector<double> samples_ms) {
  TimingSummary s;
  if (samples_ms.empty()) return s;
  std::sort(samples_ms.begin(), samples_ms.end());
  const auto rank = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(samples_ms.size())));
    return samples_ms[std::min(samples_ms.size() - 1, i == 0 ? 0 : i - 1)];
  };
  const std::size_t n = samples_ms.size();
  s.median = n % 2 == 1 ? samples_ms[n / 2] : 0.5 * (samples_ms[n / 2 - 1] + samples_ms[n / 2]);
  s.p99 = rank(0.99);
  s.max = samples_ms.back();
  return s;
}

void RunRecorder::reserve(std::size_t frames) {
  for (auto* series : {&total_ms_, &preprocess_ms_, &track_ms_, &integrate_ms_, &raycast_ms_}) series->reserve(frames);
}

void RunRecorder::record(const pipe::FrameResult& frame) {
  total_ms_.push_back(frame.times.total_ms);
  preprocess_ms_.push_back(frame.times.preprocess_ms);
  track_ms_.push_back(frame.times.track_ms);
  // A stage that did not run (a lost frame, or the deadline policy skipping it) adds no sample:
  // its zeros would pull the medians down.
  if (frame.integrated) integrate_ms_.push_back(frame.times.integrate_ms);
  if (frame.raycast) raycast_ms_.push_back(frame.times.raycast_ms);
  if (frame.track.state == pipe::TrackingState::ok) ++tracked_;
}

TimingSummary RunRecorder::stage_ms(const std::string& stage) const {
  if (stage == "preprocess") return summarise(preprocess_ms_);
  if (stage == "track") return summarise(track_ms_);
  if (stage == "integrate") return summarise(integrate_ms_);
  if (stage == "raycast") return summarise(raycast_ms_);
  return {};
}

std::string run_report_json(const RunRecorder& recorder, const pipe::Pipeline& pipeline, const RunFacts& facts) {
  using nlohmann::json;
  const auto& volume = pipeline.volume();
  const auto& K = pipeline.compute_intrinsics();
  const auto summary = [](const TimingSummary& t) {
    return json{{"median", t.median}, {"p99", t.p99}, {"max", t.max}};
  };
  json report;
  report["frames"] = recorder.frames();
  report["tracked"] = recorder.tracked();
  report["lost"] = recorder.lost();
  report["dropped"] = recorder.dropped();
  report["compute_width"] = K.width;
  report["compute_height"] = K.height;
  report["volume"] = {{"resolution", {volume.resolution().x(), volume.resolution().y(), volume.resolution().z()}},
                      {"size_m",
                       {as_decimal(volume.config().size_m.x()), as_decimal(volume.config().size_m.y()),
                        as_decimal(volume.config().size_m.z())}},
                      {"bytes", volume.bytes()},
                      {"truncation_m", as_decimal(volume.truncation())}};
  report["frame_ms"] = summary(recorder.frame_ms());
  json stages;
  for (const char* stage : {"preprocess", "track", "integrate", "raycast"})
    stages[stage] = summary(recorder.stage_ms(stage));
  report["stage_ms"] = stages;
  report["allocations_after_init"] = facts.allocations_after_init;
  report["peak_rss_mib"] = facts.peak_rss_mib;
  report["pipeline_bytes"] = pipeline.memory_bytes();
  report["kernels"] = facts.kernels;
  report["sensor"] = {{"reconnects", facts.sensor.reconnects}, {"corrupt_dropped", facts.sensor.corrupt_dropped}};
  const pipe::DeadlineCounters& d = pipeline.deadline().counters();
  report["deadline"] = {{"enabled", pipeline.config().deadline.enabled},
                        {"budget_ms", as_decimal(pipeline.config().deadline.budget_ms)},
                        {"max_level", d.max_level},
                        {"escalations", d.escalations},
                        {"recoveries", d.recoveries},
                        {"raycasts_skipped", d.raycasts_skipped},
                        {"icp_reduced_frames", d.icp_reduced_frames},
                        {"integrations_skipped", d.integrations_skipped}};
  report["partial"] = facts.partial;
  return report.dump(2) + "\n";
}

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

}  // namespace sf::fw
