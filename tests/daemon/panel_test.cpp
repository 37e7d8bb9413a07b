// The buttons and the status LED on simulated GPIO lines (drivers/gpio's SimGpioInputs / SimGpioOutput on a manual
// clock): a bouncy press acts once, each button does its own thing, a failing line is logged once and does not
// spin, and the LED's pattern follows the daemon's state.
#include "facelight/daemon/panel.hpp"

#include <gtest/gtest.h>

using namespace facelight;
using namespace facelight::daemon;
using drivers::LedPattern;

TEST(Panel, TheLedSaysWhatTheDaemonIsDoing) {
  PanelState s;
  EXPECT_EQ(ledPatternFor(s).pattern, LedPattern::SlowBlink);  // no estimate yet
  s.ready = true;
  s.healthy = true;
  EXPECT_EQ(ledPatternFor(s).pattern, LedPattern::Heartbeat);
  s.user = UserLearner::Stage::Face;
  EXPECT_EQ(ledPatternFor(s).pattern, LedPattern::FastBlink);
  s.recording = true;  // the record button's answer outranks the learning
  EXPECT_EQ(ledPatternFor(s).pattern, LedPattern::On);
  s.recording = false;
  s.user = UserLearner::Stage::Learnt;
  s.imuFaulty = true;
  EXPECT_EQ(ledPatternFor(s).pattern, LedPattern::ErrorCode);
  EXPECT_EQ(ledPatternFor(s).code, 2);
  s.healthy = false;
  EXPECT_EQ(ledPatternFor(s).code, 1);  // a stale worker outranks the IMU
  s.recording = true;
  EXPECT_EQ(ledPatternFor(s).code, 1);  // and the recording
  s = {};
  s.fatal = true;
  EXPECT_EQ(ledPatternFor(s).code, 1);  // even before the first estimate
}

TEST(Panel, ButtonsActOnceAPressAndTheLedBlinks) {
  drivers::ManualClock clock(Timestamp{std::chrono::seconds(10)});
  drivers::SimGpioInputs inputs(clock, 3, true);  // active-low buttons, released (high)
  auto buttons = drivers::Buttons::open(inputs, clock, {{"calibrate", true}, {"snapshot", true}, {"record", true}});
  ASSERT_TRUE(buttons.ok()) << buttons.error().message;
  drivers::SimGpioOutput line(clock);
  drivers::StatusLed led(line);
  Panel panel(buttons->get(), &led, clock);
  int forgets = 0, snapshots = 0, records = 0;
  std::vector<std::string> logs;
  std::vector<GpioEvent> edges;
  const PanelActions actions{[&] { ++forgets; }, [&] { ++snapshots; }, [&](const std::string& l) { logs.push_back(l); },
                             [&] { ++records; }, [&](const GpioEvent& e) { edges.push_back(e); }};
  const Timestamp t0 = clock.now();
  inputs.injectBouncyPress(0, t0 + Duration(std::chrono::milliseconds(100)), std::chrono::milliseconds(300), 3,
                           std::chrono::milliseconds(2));
  inputs.injectBouncyPress(1, t0 + Duration(std::chrono::milliseconds(700)), std::chrono::milliseconds(200), 2,
                           std::chrono::milliseconds(2));
  inputs.injectBouncyPress(2, t0 + Duration(std::chrono::milliseconds(1200)), std::chrono::milliseconds(200), 0,
                           std::chrono::milliseconds(2));
  PanelState healthy;
  healthy.ready = healthy.healthy = true;
  healthy.user = UserLearner::Stage::Learnt;
  while (clock.now() - t0 < std::chrono::milliseconds(2500))
    panel.step(std::chrono::milliseconds(50), healthy, actions);
  EXPECT_EQ(forgets, 1);
  EXPECT_EQ(snapshots, 1);
  EXPECT_EQ(records, 1);
  EXPECT_EQ(panel.presses(), 3u);
  ASSERT_GE(logs.size(), 1u);
  EXPECT_NE(logs[0].find("forgetting the user"), std::string::npos);
  // Every debounced edge reaches the recording: a press and a release per button, in time order.
  ASSERT_EQ(edges.size(), 6u);
  const char* lines[] = {"calibrate", "calibrate", "snapshot", "snapshot", "record", "record"};
  for (std::size_t i = 0; i < edges.size(); ++i) {
    EXPECT_EQ(edges[i].line, lines[i]);
    EXPECT_EQ(edges[i].edge, i % 2 ? GpioEdge::Falling : GpioEdge::Rising) << i;
    if (i > 0) {
      EXPECT_GE(edges[i].stamp, edges[i - 1].stamp);
    }
  }
  // The heartbeat: two 100 ms blips every 1.2 s — 2.5 s hold at least four rising writes.
  int rises = 0;
  for (const auto& w : line.writes()) rises += w.high ? 1 : 0;
  EXPECT_GE(rises, 4);
  EXPECT_LE(rises, 6);
}

TEST(Panel, AFailingLineIsLoggedOnceAndDoesNotSpin) {
  drivers::ManualClock clock;
  drivers::SimGpioInputs inputs(clock, 1, true);
  auto buttons = drivers::Buttons::open(inputs, clock, {{"calibrate", true}});
  ASSERT_TRUE(buttons.ok());
  Panel panel(buttons->get(), nullptr, clock);
  std::vector<std::string> logs;
  const PanelActions actions{{}, {}, [&](const std::string& l) { logs.push_back(l); }, {}, {}};
  for (int i = 0; i < 3; ++i) {
    inputs.failNextWait("gpiochip0: line 17 is gone");
    const Timestamp before = clock.now();
    panel.step(std::chrono::milliseconds(50), {}, actions);
    EXPECT_GE(clock.now() - before, std::chrono::milliseconds(50));  // waited out the period
  }
  ASSERT_EQ(logs.size(), 1u);
  EXPECT_NE(logs[0].find("line 17 is gone"), std::string::npos);
}
