// FrameSetAssembler and BoundedQueue on synthetic frames: matching, reasons, buffer return.
#include <gtest/gtest.h>

#include "acquire/bounded_queue.hpp"
#include "acquire/frame_set.hpp"

namespace spancal::acquire {
namespace {

struct CountingOwner : FrameOwner {
  int returned = 0;
  void give_back(void*) override { ++returned; }
};

struct Maker {
  std::shared_ptr<CountingOwner> owner = std::make_shared<CountingOwner>();
  std::byte pixels[16]{};
  Frame make(int cam, std::int64_t t, FrameStatus st = FrameStatus::Ok, std::uint64_t id = 0) {
    FrameInfo i;
    i.camera = cam;
    i.host_time_ns = t;
    i.status = st;
    i.frame_id = id;
    i.width = 4;
    i.height = 4;
    return Frame(i, pixels, sizeof pixels, owner, pixels);
  }
};

constexpr std::int64_t ms = 1'000'000;
FrameSetConfig cfg() { return {10 * ms, 1 * ms, 100 * ms}; }

TEST(FrameSetAssembler, CompleteSetsInTriggerOrder) {
  Maker m;
  FrameSetAssembler a(3, cfg());
  a.add_trigger(0, 1000 * ms);
  a.add_trigger(1, 1020 * ms);
  a.add_frame(m.make(1, 1003 * ms));
  a.add_frame(m.make(0, 1002 * ms));
  a.add_frame(m.make(0, 1022 * ms));
  a.add_frame(m.make(1, 1021 * ms));
  a.add_frame(m.make(2, 1004 * ms));
  EXPECT_EQ(a.collect(1005 * ms).size(), 1u);  // set 0 complete, set 1 waits for camera 2
  a.add_frame(m.make(2, 1023 * ms));
  auto sets = a.collect(1024 * ms);
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(sets[0].sequence, 1u);
  EXPECT_TRUE(sets[0].complete);
  EXPECT_EQ(sets[0].frames[2].info().host_time_ns, 1023 * ms);
  EXPECT_EQ(sets[0].receive_spread_ns(), 2 * ms);
  sets.clear();
  EXPECT_EQ(m.owner->returned, 6) << "every buffer goes back once its set is gone";
}

TEST(FrameSetAssembler, MissingFrameMakesIncompleteSetOnTimeoutWithReason) {
  Maker m;
  FrameSetAssembler a(2, cfg());
  a.add_trigger(5, 0);
  a.add_frame(m.make(0, 2 * ms));
  EXPECT_TRUE(a.collect(99 * ms).empty()) << "not before the timeout";
  EXPECT_EQ(a.next_deadline_ns(), 100 * ms);
  auto sets = a.collect(100 * ms);
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_FALSE(sets[0].complete);
  ASSERT_EQ(sets[0].missing.size(), 1u);
  EXPECT_EQ(sets[0].missing[0].camera, 1);
  EXPECT_NE(sets[0].missing[0].reason.find("no frame"), std::string::npos);
  EXPECT_TRUE(sets[0].frames[0].ok());
}

TEST(FrameSetAssembler, FailedFrameIsNamedWithItsStatus) {
  Maker m;
  FrameSetAssembler a(2, cfg());
  a.add_trigger(0, 0);
  a.add_frame(m.make(0, 1 * ms));
  a.add_frame(m.make(1, 1 * ms, FrameStatus::MissingPackets, 77));
  auto sets = a.collect(2 * ms);  // all slots filled: closes at once, incomplete
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_FALSE(sets[0].complete);
  ASSERT_EQ(sets[0].missing.size(), 1u);
  EXPECT_EQ(sets[0].missing[0].camera, 1);
  EXPECT_NE(sets[0].missing[0].reason.find("77"), std::string::npos);
  EXPECT_NE(sets[0].missing[0].reason.find("missing packets"), std::string::npos);
}

TEST(FrameSetAssembler, LateFrameIsNotPinnedOnTheWrongTrigger) {
  Maker m;
  FrameSetAssembler a(2, cfg());
  a.add_trigger(0, 0);
  a.add_trigger(1, 50 * ms);
  a.add_frame(m.make(0, 1 * ms));
  a.add_frame(m.make(0, 51 * ms));
  a.add_frame(m.make(1, 52 * ms));  // camera 1 missed trigger 0: this frame belongs to 1
  // Camera 1's frame for trigger 1 proves its frame for trigger 0 is lost: both sets close
  // now, long before the 100 ms timeout.
  auto sets = a.collect(53 * ms);
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_FALSE(sets[0].complete);
  EXPECT_EQ(sets[0].missing[0].camera, 1);
  EXPECT_NE(sets[0].missing[0].reason.find("trigger 1"), std::string::npos);
  EXPECT_TRUE(sets[1].complete);
}

TEST(FrameSetAssembler, FrameBeforeAnyTriggerIsUnmatched) {
  Maker m;
  FrameSetAssembler a(1, cfg());
  a.add_trigger(0, 100 * ms);
  a.add_frame(m.make(0, 50 * ms));
  EXPECT_EQ(a.unmatched_frames(), 1u);
  EXPECT_EQ(m.owner->returned, 1);
  a.add_frame(m.make(0, 200 * ms));  // after the window
  EXPECT_EQ(a.unmatched_frames(), 2u);
}

TEST(FrameSetAssembler, UnavailableCameraClosesSetWithoutWaiting) {
  Maker m;
  FrameSetAssembler a(2, cfg());
  a.add_trigger(0, 0);
  a.add_frame(m.make(0, 1 * ms));
  a.mark_camera_unavailable(1, "camera B lost: control lost");
  auto sets = a.collect(2 * ms);
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_FALSE(sets[0].complete);
  EXPECT_EQ(sets[0].missing[0].reason, "camera B lost: control lost");
}

TEST(FrameSetAssembler, FreeRunningGroupsByReceiveTime) {
  Maker m;
  FrameSetAssembler a(2, cfg(), true);
  a.add_frame(m.make(0, 0));
  a.add_frame(m.make(1, 3 * ms));
  a.add_frame(m.make(0, 40 * ms));
  a.add_frame(m.make(1, 45 * ms));
  auto sets = a.collect(100 * ms);
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_TRUE(sets[0].complete);
  EXPECT_TRUE(sets[1].complete);
  EXPECT_EQ(sets[1].receive_spread_ns(), 5 * ms);
}

TEST(BoundedQueue, EvictsOldestAndCounts) {
  BoundedQueue<int> q(3);
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(q.push(i).has_value());
  auto ev = q.push(3);
  ASSERT_TRUE(ev.has_value());
  EXPECT_EQ(*ev, 0);
  EXPECT_EQ(q.drops(), 1u);
  EXPECT_EQ(*q.try_pop(), 1);
  EXPECT_EQ(*q.try_pop(), 2);
  EXPECT_EQ(*q.try_pop(), 3);
  EXPECT_FALSE(q.try_pop().has_value());
  EXPECT_FALSE(q.pop(std::chrono::milliseconds(5)).has_value());
}

TEST(BoundedQueue, EvictedFrameReturnsItsBuffer) {
  Maker m;
  BoundedQueue<Frame> q(1);
  q.push(m.make(0, 1));
  q.push(m.make(0, 2));  // evicted frame destroyed right here
  EXPECT_EQ(m.owner->returned, 1);
  EXPECT_EQ(q.drops(), 1u);
}

}  // namespace
}  // namespace spancal::acquire
