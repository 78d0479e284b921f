#include "pipeline/deadline.hpp"

#include <algorithm>

namespace sf::pipe {
namespace {

// Weight of the newest frame in the running averages: a few frames to react, and one slow frame
// (a page fault, another process) does not flip the level on its own.
constexpr double kNewest = 0.25;
// Going down a level needs its prediction under this share of the budget.
constexpr double kRecoverMargin = 0.85;

void blend(double& average, double sample) { average = average < 0 ? sample : average + kNewest * (sample - average); }

}  // namespace

void DeadlinePolicy::init(const DeadlineConfig& config, const IcpConfig& icp) {
  config_ = config;
  icp_ = icp;
  reset();
}

void DeadlinePolicy::reset() {
  level_ = 0;
  frame_ = 0;
  preprocess_ms_ = per_iteration_ms_ = integrate_ms_ = raycast_ms_ = -1;
  counters_ = {};
}

const char* DeadlinePolicy::describe(int level) {
  switch (level) {
    case 0: return "full rate";
    case 1: return "raycast every other frame";
    case 2: return "raycast every other frame, half the finest ICP iterations";
    default: return "raycast and integrate every other frame, half the finest ICP iterations";
  }
}

int DeadlinePolicy::planned_iterations(int level) const {
  const int finest = icp_.iterations_coarse_to_fine.back();
  return level >= 2 ? std::max(1, finest / 2) : finest;
}

double DeadlinePolicy::predicted_ms(int level) const {
  const auto known = [](double v) { return v < 0 ? 0.0 : v; };
  int iterations = planned_iterations(level);
  for (std::size_t i = 0; i + 1 < icp_.iterations_coarse_to_fine.size(); ++i)
    iterations += icp_.iterations_coarse_to_fine[i];
  const double raycast_share = level >= 1 ? 0.5 : 1.0;
  const double integrate_share = level >= 3 ? 0.5 : 1.0;
  return known(preprocess_ms_) + known(per_iteration_ms_) * iterations + known(integrate_ms_) * integrate_share +
         known(raycast_ms_) * raycast_share;
}

FramePlan DeadlinePolicy::plan() {
  FramePlan plan;
  plan.level = config_.enabled ? level_ : 0;
  const bool even = frame_ % 2 == 0;
  plan.raycast = plan.level < 1 || even;
  plan.integrate = plan.level < 3 || even;
  plan.finest_iterations = planned_iterations(plan.level);
  ++frame_;
  return plan;
}

void DeadlinePolicy::observe(const FramePlan& plan, const FrameCost& cost, bool tracked) {
  blend(preprocess_ms_, cost.preprocess_ms);
  if (cost.icp_iterations > 0) blend(per_iteration_ms_, cost.track_ms / cost.icp_iterations);
  if (cost.integrated) blend(integrate_ms_, cost.integrate_ms);
  if (cost.raycast) blend(raycast_ms_, cost.raycast_ms);
  if (tracked) {
    counters_.raycasts_skipped += !plan.raycast;
    counters_.integrations_skipped += !plan.integrate;
    counters_.icp_reduced_frames += plan.finest_iterations < icp_.iterations_coarse_to_fine.back();
  }
  if (!config_.enabled) return;

  const double budget = config_.budget_ms;
  int wanted = kMaxLevel;
  for (int level = 0; level <= kMaxLevel; ++level) {
    const double limit = level < level_ ? kRecoverMargin * budget : budget;
    if (predicted_ms(level) <= limit) {
      wanted = level;
      break;
    }
  }
  if (wanted > level_) ++counters_.escalations;
  if (wanted < level_) ++counters_.recoveries;
  level_ = wanted;
  counters_.max_level = std::max(counters_.max_level, level_);
}

}  // namespace sf::pipe
