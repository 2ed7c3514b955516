// FrameDepthStore (validate/experiment/frame_depth_store.h): the search's kept depths round-trip exactly,
// across chunk borders and for frames larger than a chunk, within the budget, once per frame.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include <warpcheck/validate/experiment/frame_depth_store.h>

namespace warpcheck {
namespace {

std::vector<float> depthOf(int frame, size_t count) {
  std::vector<float> d(count);
  for (size_t n = 0; n < count; ++n) d[n] = float(frame) * 1000.0f + float(n % 997) * 0.5f;
  return d;
}

TEST(FrameDepthStore, KeepsEveryFrameBitForBitAcrossChunks) {
  // 320x240 frames: 230 of them fill more than three 64 MB chunks.
  constexpr size_t kPixels = 320 * 240;
  FrameDepthStore store(size_t(1) << 30);
  for (int k = 0; k < 230; ++k) ASSERT_TRUE(store.keep(k, depthOf(k, kPixels)));
  for (int k = 0; k < 230; ++k) {
    const std::vector<float> expected = depthOf(k, kPixels);
    const std::span<const float> kept = store.find(k);
    ASSERT_EQ(kept.size(), kPixels);
    EXPECT_TRUE(std::equal(kept.begin(), kept.end(), expected.begin())) << "frame " << k;
  }
  EXPECT_TRUE(store.find(230).empty());
  EXPECT_TRUE(store.find(-1).empty());
}

TEST(FrameDepthStore, AFrameLargerThanAChunkGetsAChunkOfItsOwn) {
  const size_t huge = (size_t(64) << 20) / sizeof(float) + 12345;
  FrameDepthStore store(size_t(1) << 30);
  ASSERT_TRUE(store.keep(0, depthOf(0, 17)));
  ASSERT_TRUE(store.keep(1, depthOf(1, huge)));
  ASSERT_TRUE(store.keep(2, depthOf(2, 17)));
  EXPECT_EQ(store.find(1).back(), depthOf(1, huge).back());
  EXPECT_EQ(std::vector<float>(store.find(0).begin(), store.find(0).end()), depthOf(0, 17));
  EXPECT_EQ(std::vector<float>(store.find(2).begin(), store.find(2).end()), depthOf(2, 17));
}

TEST(FrameDepthStore, RefusesFramesPastTheBudgetAndKeepsTheFirstCopy) {
  FrameDepthStore store(10 * sizeof(float));
  EXPECT_TRUE(store.keep(3, depthOf(3, 6)));
  EXPECT_FALSE(store.keep(4, depthOf(4, 6)));  // 12 floats > 10
  EXPECT_TRUE(store.find(4).empty());
  EXPECT_FALSE(store.keep(3, depthOf(9, 2)));  // frame 3 is kept already
  EXPECT_EQ(store.find(3)[0], depthOf(3, 6)[0]);
  EXPECT_TRUE(store.keep(5, depthOf(5, 4)));  // exactly at the budget
  EXPECT_EQ(store.find(5).size(), 4u);
}

}  // namespace
}  // namespace warpcheck
