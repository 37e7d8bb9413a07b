#include "facelight/drivers/gpio.hpp"

#include <gtest/gtest.h>

#include "facelight/drivers/buttons.hpp"

namespace facelight::drivers {
namespace {

using namespace std::chrono_literals;

Timestamp at(Duration d) { return Timestamp{d}; }

TEST(GpioTest, MissingChipIsAClearError) {
  auto in = openLinuxGpioInputs(GpioLineRequest{"gpiochip-facelight-absent", {5, 6}, true, "facelight-test"});
  ASSERT_FALSE(in.ok());
  EXPECT_NE(in.error().message.find("gpiochip-facelight-absent"), std::string::npos);
  auto out = openLinuxGpioOutput("/dev/gpiochip-facelight-absent", 3, false);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.error().message.find("cannot open"), std::string::npos);
  EXPECT_FALSE(openLinuxGpioInputs(GpioLineRequest{"gpiochip0", {}, true, "x"}).ok());
}

TEST(ButtonsTest, BouncyPressGivesOnePressAndOneReleaseStampedAtTheFirstEdge) {
  ManualClock clock{at(10s)};
  SimGpioInputs in(clock, 3, true);  // active-low buttons idle high
  in.injectBouncyPress(1, at(10s + 100ms), 300ms, 4, 1ms);
  auto b = Buttons::open(in, clock, {{"calibrate"}, {"snapshot"}, {"record"}}, 20ms);
  ASSERT_TRUE(b.ok());
  std::vector<GpioEvent> all;
  while (clock.now() < at(11s)) {
    auto ev = (*b)->wait(100ms);
    ASSERT_TRUE(ev.ok());
    all.insert(all.end(), ev->begin(), ev->end());
  }
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].line, "snapshot");
  EXPECT_EQ(all[0].edge, GpioEdge::Rising);  // pressed
  EXPECT_EQ(all[0].stamp, at(10s + 100ms));  // the kernel stamp of the first edge, not the settle time
  EXPECT_EQ(all[1].edge, GpioEdge::Falling);
  EXPECT_EQ(all[1].stamp, at(10s + 400ms));
}

TEST(ButtonsTest, GlitchShorterThanDebounceIsIgnoredAndCounted) {
  ButtonDebouncer d({{"record"}}, {true}, 20ms);
  d.edge({at(1s), 0, GpioEdge::Falling});
  d.edge({at(1s + 2ms), 0, GpioEdge::Rising});  // back to idle within the window
  EXPECT_TRUE(d.poll(at(1s + 10ms)).empty());
  EXPECT_TRUE(d.poll(at(1s + 30ms)).empty());
  EXPECT_FALSE(d.pressed(0));
  EXPECT_EQ(d.bouncesFiltered(), 1u);
  EXPECT_FALSE(d.nextDeadline().has_value());
  // Active-high button: rising = pressed.
  ButtonDebouncer h({{"snapshot", false}}, {false}, 5ms);
  h.edge({at(2s), 0, GpioEdge::Rising});
  ASSERT_EQ(h.nextDeadline(), at(2s + 5ms));
  auto ev = h.poll(at(2s + 5ms));
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].edge, GpioEdge::Rising);
  EXPECT_TRUE(h.pressed(0));
}

TEST(ButtonsTest, BackendErrorsPropagateAndCountsMustMatch) {
  ManualClock clock;
  SimGpioInputs in(clock, 2);
  EXPECT_FALSE(Buttons::open(in, clock, {{"calibrate"}}).ok());
  auto b = Buttons::open(in, clock, {{"calibrate"}, {"record"}});
  ASSERT_TRUE(b.ok());
  in.failNextWait("line request revoked");
  auto ev = (*b)->wait(10ms);
  ASSERT_FALSE(ev.ok());
  EXPECT_NE(ev.error().message.find("revoked"), std::string::npos);
}

TEST(StatusLedTest, PatternsHaveTheirPeriodsAndDutyCycles) {
  auto duty = [](LedPattern p, int code, Duration period) {
    int on = 0;
    const int n = static_cast<int>(period / 1ms);
    for (int i = 0; i < n; ++i) on += ledLevel(p, code, i * 1ms) ? 1 : 0;
    // Periodic: the next period is identical.
    for (int i = 0; i < n; ++i) EXPECT_EQ(ledLevel(p, code, i * 1ms), ledLevel(p, code, period + i * 1ms));
    return static_cast<double>(on) / n;
  };
  EXPECT_DOUBLE_EQ(duty(LedPattern::SlowBlink, 0, 1000ms), 0.5);
  EXPECT_DOUBLE_EQ(duty(LedPattern::FastBlink, 0, 250ms), 0.5);
  EXPECT_DOUBLE_EQ(duty(LedPattern::Heartbeat, 0, 1200ms), 200.0 / 1200);
  EXPECT_DOUBLE_EQ(duty(LedPattern::ErrorCode, 3, 2400ms), 600.0 / 2400);
  EXPECT_DOUBLE_EQ(duty(LedPattern::On, 0, 10ms), 1.0);
  EXPECT_DOUBLE_EQ(duty(LedPattern::Off, 0, 10ms), 0.0);
}

TEST(StatusLedTest, WritesOnlyOnChange) {
  ManualClock clock;
  SimGpioOutput out(clock);
  StatusLed led(out);
  led.setPattern(LedPattern::SlowBlink, clock.now());
  for (int i = 0; i < 3000; ++i) {  // 3 s in 1 ms steps
    ASSERT_TRUE(led.update(clock.now()).ok());
    clock.advance(1ms);
  }
  ASSERT_EQ(out.writes().size(), 6u);  // on, off, on, off, on, off
  EXPECT_TRUE(out.writes()[0].high);
  EXPECT_EQ(out.writes()[1].t, Timestamp{500ms});
}

}  // namespace
}  // namespace facelight::drivers
