// The protocol code never allocates: this binary replaces the global allocation functions (and,
// outside the sanitizer build, malloc and friends) with counting versions and runs 10,000 cycles
// of encoding and decoding every frame.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "protocol/codec.hpp"

#define MC_TEST_ALLOC_HOOKS_IMPLEMENTATION  // this binary links no mc_test_alloc_hooks
#include "../common/alloc_hooks.hpp"

using mc_test::g_counting;
using mc_test::g_mallocs;
using mc_test::g_news;

namespace {

using namespace protocol;  // NOLINT

struct Counts {
  std::uint64_t news;
  std::uint64_t mallocs;
};

template <typename F>
Counts count_allocations(F&& f) {
  g_news = 0;
  g_mallocs = 0;
  g_counting = true;
  f();
  g_counting = false;
  return Counts{g_news.load(), g_mallocs.load()};
}

TEST(NoAlloc, CountersWork) {
  // the counting itself must see an allocation, or a zero below would prove nothing
  const Counts c = count_allocations([] {
    int* volatile p = new int(3);
    delete p;
  });
  EXPECT_EQ(c.news, 1U);
#if MC_COUNTS_MALLOC
  EXPECT_GE(c.mallocs, 1U);  // operator new above goes through malloc
  const Counts m = count_allocations([] {
    void* volatile p = std::malloc(16);
    std::free(p);
  });
  EXPECT_EQ(m.mallocs, 1U);
#endif
}

TEST(NoAlloc, TenThousandEncodeDecodeCycles) {
  E2eProtector pc[kMaxNodes];
  E2eProtector pf[kMaxNodes];
  E2eProtector pf2[kMaxNodes];
  E2eProtector pfd[kMaxNodes];
  E2eChecker cc[kMaxNodes];
  E2eChecker cf[kMaxNodes];
  E2eChecker cf2[kMaxNodes];
  E2eChecker cfd[kMaxNodes];
  for (std::uint8_t n = 1; n <= kMaxNodes; ++n) {
    pc[n - 1] = make_protector(FrameKind::kCommand, n);
    pf[n - 1] = make_protector(FrameKind::kFeedback, n);
    pf2[n - 1] = make_protector(FrameKind::kFeedback2, n);
    pfd[n - 1] = make_protector(FrameKind::kFeedbackFd, n);
    cc[n - 1] = make_checker(FrameKind::kCommand, n);
    cf[n - 1] = make_checker(FrameKind::kFeedback, n);
    cf2[n - 1] = make_checker(FrameKind::kFeedback2, n);
    cfd[n - 1] = make_checker(FrameKind::kFeedbackFd, n);
  }
  E2eProtector pp = make_protector(FrameKind::kPackedCommand, 0);
  E2eChecker cp = make_checker(FrameKind::kPackedCommand, 0);
  canopen::SyncCounter sync_tx;
  canopen::SyncUnwrapper sync_rx;
  RejectCounters rej;
  std::uint64_t accepted_frames = 0;
  std::uint64_t last_cycle = 0;

  const Counts c = count_allocations([&] {
    for (int cycle = 0; cycle < 10000; ++cycle) {
      hal::CanFrame f;
      const double x = 0.001 * (cycle % 1000) - 0.5;
      canopen::Sync s{sync_tx.next()};
      (void)canopen::encode_sync(s, f);
      canopen::Sync s_out;
      if (accepted(canopen::decode_sync(f, s_out, rej)))
        last_cycle = sync_rx.update(s_out.counter).cycle;

      PackedCommand pk;
      pk.count = kMaxNodes;
      for (std::uint8_t n = 1; n <= kMaxNodes; ++n) {
        const std::uint8_t i = static_cast<std::uint8_t>(n - 1);
        pk.axes[i] = DriveCommand{0x000F, x * n};
        DriveCommand cmd_out;
        (void)encode_command(DriveCommand{0x000F, x * n}, n, pc[i], f);
        accepted_frames += accepted(decode_command(f, n, cc[i], cmd_out, rej)) ? 1U : 0U;
        DriveFeedback fb_out;
        (void)encode_feedback(DriveFeedback{0x0627, x, {}}, n, pf[i], f);
        accepted_frames += accepted(decode_feedback(f, n, cf[i], fb_out, rej)) ? 1U : 0U;
        DriveFeedback2 fb2_out;
        (void)encode_feedback2(DriveFeedback2{x, x, {}}, n, pf2[i], f);
        accepted_frames += accepted(decode_feedback2(f, n, cf2[i], fb2_out, rej)) ? 1U : 0U;
        DriveFeedbackFd fd_out;
        (void)encode_feedback_fd(DriveFeedbackFd{0x0627, x, x, x, {}}, n, pfd[i], f);
        accepted_frames += accepted(decode_feedback_fd(f, n, cfd[i], fd_out, rej)) ? 1U : 0U;
        (void)classify(f);
      }
      PackedCommand pk_out;
      (void)encode_packed_command(pk, pp, f);
      accepted_frames += accepted(decode_packed_command(f, cp, pk_out, rej)) ? 1U : 0U;
      // a rejected frame on every cycle as well
      f.data[5] ^= 0xFFU;
      (void)decode_packed_command(f, cp, pk_out, rej);
    }
  });
  EXPECT_EQ(c.news, 0U);
#if MC_COUNTS_MALLOC
  EXPECT_EQ(c.mallocs, 0U);
#endif
  // the loop did its work: 10000 cycles x (8 nodes x 4 frames + 1 packed) accepted
  EXPECT_EQ(accepted_frames, 10000U * 33U);
  EXPECT_EQ(rej.bad_crc, 10000U);
  EXPECT_EQ(rej.total(), 10000U);
  EXPECT_EQ(last_cycle, 9999U);
}

}  // namespace
