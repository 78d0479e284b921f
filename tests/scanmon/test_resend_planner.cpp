#include <gtest/gtest.h>

#include "scanmon/resend_planner.hpp"

namespace sf::scanmon {
namespace {

using Missing = bus::MeshReassembler::Missing;

constexpr ResendTiming kTiming{.idle_us = 300, .first_backoff_us = 100, .max_backoff_us = 400};

TEST(ResendPlanner, AsksForAGapAtOnceButNotForChunksThatMayStillCome) {
  ResendPlanner planner(kTiming);
  planner.chunk_stored(7, 0, 1000);
  planner.chunk_stored(7, 2, 1010);  // 1 is missing; 3..9 not sent yet
  const std::vector<Missing> missing{{7, 1, 1}, {7, 3, 9}};
  const auto due = planner.due(missing, 1020);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].first_chunk, 1);
  EXPECT_EQ(due[0].last_chunk, 1);
}

TEST(ResendPlanner, AsksForTheRestOnceTheMeshIsQuiet) {
  ResendPlanner planner(kTiming);
  planner.chunk_stored(7, 0, 1000);
  const std::vector<Missing> missing{{7, 1, 9}};
  EXPECT_TRUE(planner.due(missing, 1299).empty());
  const auto due = planner.due(missing, 1300);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].last_chunk, 9);
}

TEST(ResendPlanner, AsksForTheRestAtOnceWhenAnotherMeshStarts) {
  ResendPlanner planner(kTiming);
  planner.chunk_stored(7, 0, 1000);
  planner.chunk_stored(8, 0, 1001);
  const auto due = planner.due({{7, 1, 9}, {8, 1, 3}}, 1002);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].mesh_id, 7);
}

TEST(ResendPlanner, BacksOffDoublingUpToTheMaximum) {
  ResendPlanner planner(kTiming);
  planner.chunk_stored(7, 5, 0);
  const std::vector<Missing> missing{{7, 0, 4}};
  std::vector<std::int64_t> asked_at;
  for (std::int64_t now = 0; now <= 2000; now += 10)
    if (!planner.due(missing, now).empty()) asked_at.push_back(now);
  // 0, then +100, +200, +400, +400, ...
  ASSERT_GE(asked_at.size(), 5u);
  EXPECT_EQ(asked_at[0], 0);
  EXPECT_EQ(asked_at[1], 100);
  EXPECT_EQ(asked_at[2], 300);
  EXPECT_EQ(asked_at[3], 700);
  EXPECT_EQ(asked_at[4], 1100);
}

TEST(ResendPlanner, ForgetsACompletedMesh) {
  ResendPlanner planner(kTiming);
  planner.chunk_stored(7, 5, 0);
  planner.forget(7);
  EXPECT_TRUE(planner.due({{7, 0, 4}}, 10'000).empty());
}

TEST(ResendPlanner, ForgetsTheMeshesThatWaitedLongestWhenTheReassemblerEvicts) {
  ResendPlanner planner(kTiming);
  planner.chunk_stored(7, 5, 0);
  planner.chunk_stored(8, 5, 10);
  planner.keep_at_most(1);
  const auto due = planner.due({{7, 0, 4}, {8, 0, 4}}, 20);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].mesh_id, 8);
}

}  // namespace
}  // namespace sf::scanmon
