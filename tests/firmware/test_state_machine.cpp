#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/appliance/state_machine.hpp"

namespace sf::fw::app {
namespace {

std::vector<State> all_states() {
  std::vector<State> out;
  for (int i = 0; i < kStateCount; ++i) out.push_back(static_cast<State>(i));
  return out;
}

// States reachable from `from` through the table, `from` included.
std::set<State> reachable(State from) {
  std::set<State> seen{from};
  std::vector<State> todo{from};
  while (!todo.empty()) {
    const State s = todo.back();
    todo.pop_back();
    for (const Transition& row : transitions())
      if (row.from == s && seen.insert(row.to).second) todo.push_back(row.to);
  }
  return seen;
}

// Runs events from `start` and returns the states after each; an event with no row leaves the
// state as it was, as the Appliance does.
std::vector<State> run(State start, const std::vector<Event>& events, std::vector<Action>* actions = nullptr) {
  std::vector<State> out;
  State s = start;
  for (Event e : events) {
    const Transition* row = find_transition(s, e);
    if (row) s = row->to;
    if (actions) actions->push_back(row ? row->action : Action::none);
    out.push_back(s);
  }
  return out;
}

TEST(StateMachine, StateNumbersAreTheWireNumbers) {
  // status_t.state carries these numbers: they are appended to, never renumbered.
  EXPECT_EQ(static_cast<int>(State::boot), 0);
  EXPECT_EQ(static_cast<int>(State::idle), 1);
  EXPECT_EQ(static_cast<int>(State::scanning), 2);
  EXPECT_EQ(static_cast<int>(State::lost_tracking), 3);
  EXPECT_EQ(static_cast<int>(State::paused), 4);
  EXPECT_EQ(static_cast<int>(State::finalizing), 5);
  EXPECT_EQ(static_cast<int>(State::exporting), 6);
  EXPECT_EQ(static_cast<int>(State::error), 7);
  EXPECT_EQ(kStateCount, 8);
}

TEST(StateMachine, NamesRoundTrip) {
  std::set<std::string> names;
  for (State s : all_states()) {
    State parsed{};
    ASSERT_TRUE(parse_state(to_string(s), parsed)) << to_string(s);
    EXPECT_EQ(parsed, s);
    names.insert(to_string(s));
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(kStateCount));
  State unused{};
  EXPECT_FALSE(parse_state("scanning ", unused));
  EXPECT_FALSE(parse_state(nullptr, unused));
  for (int i = 0; i < kEventCount; ++i) EXPECT_STRNE(to_string(static_cast<Event>(i)), "?");
  for (int i = 0; i < kActionCount; ++i) EXPECT_STRNE(to_string(static_cast<Action>(i)), "?");
  EXPECT_STREQ(to_string(static_cast<Event>(kEventCount)), "?");
}

TEST(StateMachine, NoDuplicateRows) {
  std::set<std::pair<State, Event>> keys;
  for (const Transition& row : transitions())
    EXPECT_TRUE(keys.insert({row.from, row.event}).second)
        << "two rows for " << to_string(row.from) << " + " << to_string(row.event);
}

TEST(StateMachine, FindTransitionReturnsTheTableRow) {
  for (const Transition& row : transitions()) {
    const Transition* found = find_transition(row.from, row.event);
    ASSERT_NE(found, nullptr);
    EXPECT_EQ(found, &row);
  }
  EXPECT_EQ(find_transition(State::idle, Event::tracking_lost), nullptr);
  EXPECT_EQ(find_transition(State::finalizing, Event::terminate), nullptr);
}

TEST(StateMachine, EveryStateIsReachableFromBoot) {
  const std::set<State> seen = reachable(State::boot);
  for (State s : all_states()) EXPECT_TRUE(seen.count(s)) << to_string(s) << " cannot be reached from boot";
}

TEST(StateMachine, EveryStateHasAWayBackToIdle) {
  for (State s : all_states())
    EXPECT_TRUE(reachable(s).count(State::idle)) << to_string(s) << " never gets back to idle";
}

TEST(StateMachine, EveryStateButBootAnswersTerminateOrFinishesFirst) {
  // SIGTERM: idle, error and boot shut down at once; a scan is finalized first; finalizing and
  // exporting have no terminate row (the Appliance shuts down when they reach idle or error).
  for (State s : {State::boot, State::idle, State::error}) {
    const Transition* row = find_transition(s, Event::terminate);
    ASSERT_NE(row, nullptr) << to_string(s);
    EXPECT_EQ(row->action, Action::shut_down);
    EXPECT_EQ(row->to, s);
  }
  for (State s : {State::scanning, State::lost_tracking, State::paused}) {
    const Transition* row = find_transition(s, Event::terminate);
    ASSERT_NE(row, nullptr) << to_string(s);
    EXPECT_EQ(row->to, State::finalizing);
    EXPECT_EQ(row->action, Action::finalize_scan);
  }
  EXPECT_EQ(find_transition(State::exporting, Event::terminate), nullptr);
}

TEST(StateMachine, ScanStopFinalizesExportsAndReturnsToIdle) {
  std::vector<Action> actions;
  const auto states =
      run(State::boot,
          {Event::booted, Event::start_stop_pressed, Event::start_stop_pressed, Event::finalized, Event::exported},
          &actions);
  EXPECT_EQ(states,
            (std::vector<State>{State::idle, State::scanning, State::finalizing, State::exporting, State::idle}));
  EXPECT_EQ(actions, (std::vector<Action>{Action::none, Action::begin_scan, Action::finalize_scan, Action::write_export,
                                          Action::none}));
}

TEST(StateMachine, LongPressDiscardsFromEveryScanState) {
  for (State s : {State::scanning, State::lost_tracking, State::paused}) {
    const Transition* row = find_transition(s, Event::start_stop_long);
    ASSERT_NE(row, nullptr) << to_string(s);
    EXPECT_EQ(row->to, State::idle);
    EXPECT_EQ(row->action, Action::discard_scan);
  }
}

TEST(StateMachine, TrackingLossPausesIntegrationAndRecovers) {
  const auto states = run(
      State::scanning, {Event::tracking_lost, Event::tracking_recovered, Event::tracking_lost, Event::reset_pressed});
  EXPECT_EQ(states, (std::vector<State>{State::lost_tracking, State::scanning, State::lost_tracking, State::scanning}));
}

TEST(StateMachine, SensorLossPausesAndResumesTheSameScan) {
  std::vector<Action> actions;
  const auto states = run(State::scanning, {Event::sensor_lost, Event::sensor_back}, &actions);
  EXPECT_EQ(states, (std::vector<State>{State::paused, State::scanning}));
  // The model is kept: neither move resets or discards it.
  EXPECT_EQ(actions, (std::vector<Action>{Action::none, Action::none}));
  EXPECT_EQ(run(State::lost_tracking, {Event::sensor_lost}), std::vector<State>{State::paused});
}

TEST(StateMachine, ResetClearsTheVolumeInAScanAndAnErrorOtherwise) {
  EXPECT_EQ(find_transition(State::scanning, Event::reset_pressed)->action, Action::reset_volume);
  EXPECT_EQ(find_transition(State::paused, Event::reset_pressed)->action, Action::reset_volume);
  const Transition* clear = find_transition(State::error, Event::reset_pressed);
  ASSERT_NE(clear, nullptr);
  EXPECT_EQ(clear->action, Action::clear_error);
  EXPECT_EQ(clear->to, State::idle);
  EXPECT_EQ(find_transition(State::idle, Event::reset_pressed), nullptr);
}

TEST(StateMachine, FailedExportIsHeldAndRetriedByExport) {
  std::vector<Action> actions;
  const auto states = run(State::exporting,
                          {Event::export_failed, Event::export_pressed, Event::export_failed, Event::reset_pressed,
                           Event::export_pressed, Event::exported},
                          &actions);
  EXPECT_EQ(states, (std::vector<State>{State::error, State::exporting, State::error, State::idle, State::exporting,
                                        State::idle}));
  EXPECT_EQ(actions, (std::vector<Action>{Action::hold_export, Action::write_export, Action::hold_export,
                                          Action::clear_error, Action::write_export, Action::none}));
}

TEST(StateMachine, ExportDuringAScanFinishesIt) {
  for (State s : {State::scanning, State::lost_tracking, State::paused})
    EXPECT_EQ(find_transition(s, Event::export_pressed)->action, Action::finalize_scan) << to_string(s);
}

TEST(StateMachine, AnEmptyModelReturnsToIdleWithoutExporting) {
  const Transition* row = find_transition(State::finalizing, Event::finalized_empty);
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->to, State::idle);
  EXPECT_EQ(row->action, Action::report_error);
}

TEST(StateMachine, BootFailureIsAnError) {
  EXPECT_EQ(run(State::boot, {Event::boot_failed}), std::vector<State>{State::error});
}

TEST(StateMachine, ButtonsOutsideTheirStatesAreIgnored) {
  EXPECT_EQ(find_transition(State::finalizing, Event::start_stop_pressed), nullptr);
  EXPECT_EQ(find_transition(State::exporting, Event::start_stop_long), nullptr);
  EXPECT_EQ(find_transition(State::idle, Event::start_stop_long), nullptr);
  EXPECT_EQ(find_transition(State::error, Event::start_stop_pressed), nullptr);
}

}  // namespace
}  // namespace sf::fw::app
