// Debounce, long press and script parsing of the simulated buttons, on a ManualClock: every
// poll() that has to wait jumps the clock straight to the next deadline.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hal/button_logic.hpp"
#include "hal/sim/button_script.hpp"
#include "hal/sim/buttons_sim.hpp"

namespace sf::hal {
namespace {

using sim::ButtonsSim;

std::vector<ButtonEvent> drain(Buttons& buttons, int timeout_ms = 100000) {
  std::vector<ButtonEvent> events;
  ButtonEvent event;
  for (;;) {
    const Status s = buttons.poll(event, timeout_ms);
    if (!s) {
      EXPECT_EQ(s.code(), StatusCode::end_of_stream) << s.message();
      return events;
    }
    events.push_back(event);
  }
}

TEST(ButtonsSim, CleanPressGivesPressAndReleaseAtTheirTimes) {
  ManualClock clock(1000);
  ButtonsSim buttons({}, clock);
  ASSERT_TRUE(buttons.open_text("100 start_stop down\n400 start_stop up\n", "t.txt"));
  const auto events = drain(buttons);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].button, Button::start_stop);
  EXPECT_EQ(events[0].edge, ButtonEdge::press);
  EXPECT_EQ(events[0].time_ms, 1100);
  EXPECT_EQ(events[1].edge, ButtonEdge::release);
  EXPECT_EQ(events[1].time_ms, 1400);
  EXPECT_EQ(events[1].held_ms, 300);
}

TEST(ButtonsSim, BouncesUnder20msAreIgnored) {
  ManualClock clock;
  ButtonsSim buttons({}, clock);
  // A contact that chatters for 12 ms on the way down and 15 ms on the way up, and a 19 ms
  // glitch on its own: one press and one release, stamped at the last bounce.
  ASSERT_TRUE(
      buttons.open_text("100 reset down\n104 reset up\n107 reset down\n112 reset up\n"
                        "112 reset down\n"
                        "600 reset up\n605 reset down\n615 reset up\n"
                        "2000 export down\n2019 export up\n",
                        "bounce.txt"));
  const auto events = drain(buttons);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].button, Button::reset);
  EXPECT_EQ(events[0].edge, ButtonEdge::press);
  EXPECT_EQ(events[0].time_ms, 112);
  EXPECT_EQ(events[1].edge, ButtonEdge::release);
  EXPECT_EQ(events[1].time_ms, 615);
}

TEST(ButtonsSim, PressHeldExactly20msCounts) {
  ManualClock clock;
  ButtonsSim buttons({}, clock);
  ASSERT_TRUE(buttons.open_text("0 export down\n20 export up\n", "edge.txt"));
  const auto events = drain(buttons);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].edge, ButtonEdge::press);
  EXPECT_EQ(events[1].edge, ButtonEdge::release);
  EXPECT_EQ(events[1].held_ms, 20);
}

TEST(ButtonsSim, LongPressFiresOnceWhileHeld) {
  ManualClock clock;
  ButtonsSim buttons({20, 1500}, clock);
  ASSERT_TRUE(buttons.open_text("0 start_stop down\n3000 start_stop up\n", "long.txt"));
  const auto events = drain(buttons);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].edge, ButtonEdge::press);
  EXPECT_EQ(events[1].edge, ButtonEdge::long_press);
  EXPECT_EQ(events[1].time_ms, 1500);
  EXPECT_EQ(events[1].held_ms, 1500);
  EXPECT_EQ(events[2].edge, ButtonEdge::release);
  EXPECT_EQ(events[2].held_ms, 3000);
}

TEST(ButtonsSim, ShortPressIsNoLongPressAndABounceDoesNotRestartTheHold) {
  ManualClock clock;
  ButtonsSim buttons({20, 1000}, clock);
  // 900 ms press: no long press. Then a held press with a 5 ms bounce at 2500: long press at
  // 2000 + 1000, measured from the first press.
  ASSERT_TRUE(buttons.open_text(
      "0 start_stop down\n900 start_stop up\n2000 start_stop down\n2500 start_stop up\n2505 start_stop down\n"
      "4000 start_stop up\n",
      "hold.txt"));
  const auto events = drain(buttons);
  ASSERT_EQ(events.size(), 5u);
  EXPECT_EQ(events[1].edge, ButtonEdge::release);
  EXPECT_EQ(events[2].edge, ButtonEdge::press);
  EXPECT_EQ(events[2].time_ms, 2000);
  EXPECT_EQ(events[3].edge, ButtonEdge::long_press);
  EXPECT_EQ(events[3].time_ms, 3000);
  EXPECT_EQ(events[4].edge, ButtonEdge::release);
  EXPECT_EQ(events[4].held_ms, 2000);
}

TEST(ButtonsSim, PollTimesOutBeforeTheNextStep) {
  ManualClock clock;
  ButtonsSim buttons({}, clock);
  ASSERT_TRUE(buttons.open_text("500 reset down\n", "t.txt"));
  ButtonEvent event;
  const Status s = buttons.poll(event, 100);
  EXPECT_EQ(s.code(), StatusCode::timeout);
  EXPECT_EQ(clock.now_ms(), 100);
  ASSERT_TRUE(buttons.poll(event, 1000));
  EXPECT_EQ(event.time_ms, 500);
  EXPECT_TRUE(buttons.is_down(Button::reset));
  EXPECT_FALSE(buttons.is_down(Button::export_mesh));
}

TEST(ButtonsSim, TwoButtonsInterleaveInTimeOrder) {
  ManualClock clock;
  ButtonsSim buttons({}, clock);
  ASSERT_TRUE(buttons.open_text("0 reset down\n10 export down\n100 export up\n200 reset up\n", "two.txt"));
  const auto events = drain(buttons);
  ASSERT_EQ(events.size(), 4u);
  for (std::size_t i = 1; i < events.size(); ++i) EXPECT_LE(events[i - 1].time_ms, events[i].time_ms);
  EXPECT_EQ(events[0].button, Button::reset);
  EXPECT_EQ(events[1].button, Button::export_mesh);
}

TEST(ButtonScript, CommentsBlankLinesTabsAndCrlfAreAccepted) {
  std::vector<sim::ScriptStep> steps;
  ASSERT_TRUE(sim::parse_button_script("# start\n\n  10\tstart_stop  down # press\r\n20 start_stop up", "s", steps));
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[0], (sim::ScriptStep{10, Button::start_stop, true}));
  EXPECT_EQ(steps[1], (sim::ScriptStep{20, Button::start_stop, false}));
}

struct BadScript {
  const char* text;
  const char* message;
};

TEST(ButtonScript, ErrorsNameFileLineAndTheBadToken) {
  const BadScript cases[] = {
      {"10 start_stop down\n20 stat up\n", "b.txt:2: unknown button 'stat' (expected start_stop, reset or export)"},
      {"x1 reset down\n", "b.txt:1: bad time 'x1' (expected milliseconds since start, 0..31536000000)"},
      {"-5 reset down\n", "b.txt:1: bad time '-5'"},
      {"5 reset pressed\n", "b.txt:1: bad level 'pressed' (expected down or up)"},
      {"5 reset\n", "b.txt:1: missing down|up after 'reset'"},
      {"5\n", "b.txt:1: missing BUTTON after '5'"},
      {"5 reset down now\n", "b.txt:1: unexpected 'now' after the level"},
      {"\n\n50 reset down\n40 reset up\n", "b.txt:4: time 40 is before line 3's 50 (times must not go back)"},
      {"5 re\x01set down\n", "b.txt:1: unknown button 're\\x01set'"},
  };
  for (const BadScript& c : cases) {
    std::vector<sim::ScriptStep> steps{{1, Button::reset, true}};
    const Status s = sim::parse_button_script(c.text, "b.txt", steps);
    ASSERT_FALSE(s) << c.text;
    EXPECT_EQ(s.code(), StatusCode::invalid_argument);
    EXPECT_EQ(s.message().rfind(c.message, 0), 0u) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos);
    EXPECT_EQ(steps.size(), 1u) << "a failed parse changed its output";
  }
}

TEST(ButtonScript, OverlongLineIsRefused) {
  std::vector<sim::ScriptStep> steps;
  const std::string line = "5 reset down #" + std::string(300, 'x');
  const Status s = sim::parse_button_script(line, "long.txt", steps);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "long.txt:1: line is longer than 256 characters");
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (std::filesystem::temp_directory_path() / "sf-buttons-XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

using ButtonsSimFile = TempDir;

TEST_F(ButtonsSimFile, ScriptFileErrorNamesThePath) {
  const auto path = dir_ / "buttons.txt";
  std::ofstream(path) << "0 start_stop down\n10 start_stop sideways\n";
  ButtonsSim buttons;
  const Status s = buttons.open(path.string());
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), path.string() + ":2: bad level 'sideways' (expected down or up)");
}

TEST_F(ButtonsSimFile, MissingScriptIsNotFound) {
  ButtonsSim buttons;
  const Status s = buttons.open((dir_ / "nope.txt").string());
  EXPECT_EQ(s.code(), StatusCode::not_found);
  EXPECT_NE(s.message().find("nope.txt"), std::string::npos) << s.message();
}

TEST_F(ButtonsSimFile, FifoLinesTakeEffectAsTheyArrive) {
  const auto path = dir_ / "buttons.fifo";
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  ButtonsSim buttons;  // real clock: a FIFO is read in real time
  ASSERT_TRUE(buttons.open(path.string()));
  ButtonEvent event;
  EXPECT_EQ(buttons.poll(event, 30).code(), StatusCode::timeout);

  const int writer = ::open(path.c_str(), O_WRONLY);
  ASSERT_GE(writer, 0);
  const std::string lines = "0 export down\n";  // already due: it counts from when it is read
  ASSERT_EQ(::write(writer, lines.data(), lines.size()), static_cast<ssize_t>(lines.size()));
  ::close(writer);  // a writer leaving does not end the FIFO
  ASSERT_TRUE(buttons.poll(event, 2000));
  EXPECT_EQ(event.button, Button::export_mesh);
  EXPECT_EQ(event.edge, ButtonEdge::press);
  EXPECT_EQ(buttons.poll(event, 30).code(), StatusCode::timeout);
}

TEST_F(ButtonsSimFile, StreamParseErrorFailsPollWithItsLine) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ButtonsSim buttons;
  ASSERT_TRUE(buttons.open_stream(fds[0], "stdin", true));
  const std::string lines = "# ok\n0 reset dwn\n";
  ASSERT_EQ(::write(fds[1], lines.data(), lines.size()), static_cast<ssize_t>(lines.size()));
  ::close(fds[1]);
  ButtonEvent event;
  const Status s = buttons.poll(event, 1000);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "stdin:2: bad level 'dwn' (expected down or up)");
}

TEST_F(ButtonsSimFile, PipedScriptKeepsItsTimesAndEnds) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ButtonsSim buttons;
  ASSERT_TRUE(buttons.open_stream(fds[0], "pipe", true));
  const std::string lines = "50 reset down\n120 reset up";  // no newline at the end
  ASSERT_EQ(::write(fds[1], lines.data(), lines.size()), static_cast<ssize_t>(lines.size()));
  ::close(fds[1]);
  const auto events = drain(buttons, 2000);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1].edge, ButtonEdge::release);
  EXPECT_EQ(events[1].held_ms, 70);
}

TEST(ButtonLogic, FullQueueDropsAndCounts) {
  ButtonLogic logic;
  for (int i = 0; i < 40; ++i) {
    logic.raw(Button::reset, true, i * 100);
    logic.raw(Button::reset, false, i * 100 + 50);
  }
  logic.advance(10000);
  EXPECT_EQ(logic.dropped(), 80u - ButtonLogic::kQueueSize);
  ButtonEvent event;
  ASSERT_TRUE(logic.pop(event));
  EXPECT_EQ(event.time_ms, 0);
}

TEST(ButtonLogic, SeededHeldButtonGivesNoPressAndNoLongPress) {
  ButtonLogic logic({20, 100});
  logic.seed(Button::start_stop, true, 0);
  logic.advance(1000);
  ButtonEvent event;
  EXPECT_FALSE(logic.pop(event));
  EXPECT_TRUE(logic.is_down(Button::start_stop));
}

TEST(ButtonTiming, OutOfRangeValuesAreNamed) {
  EXPECT_EQ(validate(ButtonTiming{0, 1500}).message(), "buttons: debounce_ms = 0 is out of range [1, 1000]");
  EXPECT_EQ(validate(ButtonTiming{20, 10}).message(),
            "buttons: long_press_ms = 10 is out of range (debounce_ms, 60000]");
  EXPECT_TRUE(validate(ButtonTiming{}));
}

}  // namespace
}  // namespace sf::hal
