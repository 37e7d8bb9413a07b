#include "facelight/drivers/mailbox.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>

namespace facelight::drivers {
namespace {

using std::chrono::milliseconds;

// The depth-1 mailbox: the newest value wins and a replaced one is counted; a taken value is counted "in hand" in the
// same step as the slot empties, so a watcher reading pending() and then the count always finds it in one place.
TEST(LatestMailbox, TheNewestWinsAndATakenValueIsHeldUntilGivenBack) {
  LatestMailbox<int> box;
  std::atomic<int> held{0};
  EXPECT_FALSE(box.take(milliseconds(1), &held).has_value());  // nothing came: nothing held
  EXPECT_EQ(held.load(), 0);
  box.put(1);
  box.put(2);
  EXPECT_EQ(box.dropped(), 1u);
  EXPECT_TRUE(box.pending());
  const auto v = box.take(milliseconds(1), &held);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(*v, 2);
  EXPECT_FALSE(box.pending());
  EXPECT_EQ(held.load(), 1);
  held.fetch_sub(1);
  box.put(3);
  EXPECT_EQ(box.take(milliseconds(1)).value_or(0), 3);  // without a count: nothing held
  EXPECT_EQ(held.load(), 0);
  box.close();
  EXPECT_FALSE(box.take(milliseconds(1000), &held).has_value());  // closed: at once, nothing held
  EXPECT_EQ(held.load(), 0);
}

}  // namespace
}  // namespace facelight::drivers
