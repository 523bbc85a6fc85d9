// The single-threaded contract both rings share (spsc_ring.h, mpmc_ring.h): capacity rounding and
// validation, full/empty edges, wrap-around, batches across the wrap point, close(), and item
// lifetime for non-trivially-copyable T (leaks show up under the asan preset).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "xacktr/core/error.h"
#include "xacktr/core/rng.h"
#include "xacktr/rings/mpmc_ring.h"
#include "xacktr/rings/spsc_ring.h"

namespace xacktr::rings {
namespace {

template <template <typename> class Ring>
struct RingKind {
  template <typename T>
  using type = Ring<T>;
};

template <typename Kind>
class RingContract : public ::testing::Test {};
using RingKinds = ::testing::Types<RingKind<SpscRing>, RingKind<MpmcRing>>;
class RingKindNames {
 public:
  template <typename Kind>
  static std::string GetName(int index) {
    return index == 0 ? "Spsc" : "Mpmc";
  }
};
TYPED_TEST_SUITE(RingContract, RingKinds, RingKindNames);

constexpr std::array<WaitMode, 3> kModes{WaitMode::kPark, WaitMode::kSpin, WaitMode::kParkPortable};

// Counts live instances, so that a ring that forgets to destroy an item (or destroys one twice)
// fails the test even without a leak checker.
struct Counted {
  static inline std::atomic<int> live{0};
  std::uint64_t value = 0;
  explicit Counted(std::uint64_t v = 0) noexcept : value(v) { live.fetch_add(1, std::memory_order_relaxed); }
  Counted(Counted&& other) noexcept : value(other.value) { live.fetch_add(1, std::memory_order_relaxed); }
  Counted& operator=(Counted&& other) noexcept = default;
  Counted(const Counted&) = delete;
  Counted& operator=(const Counted&) = delete;
  ~Counted() { live.fetch_sub(1, std::memory_order_relaxed); }
};

TYPED_TEST(RingContract, CapacityRoundsUpToAPowerOfTwo) {
  using Ring = typename TypeParam::template type<std::uint64_t>;
  const std::array<std::array<std::size_t, 2>, 7> cases{
      {{1, 1}, {2, 2}, {3, 4}, {5, 8}, {1000, 1024}, {1024, 1024}, {1025, 2048}}};
  for (const auto& [requested, expected] : cases) {
    Ring ring(requested);
    EXPECT_EQ(ring.capacity(), expected) << "requested " << requested;
    for (std::size_t i = 0; i < expected; ++i) ASSERT_TRUE(ring.try_push(i)) << "requested " << requested;
    EXPECT_FALSE(ring.try_push(std::uint64_t{99})) << "requested " << requested;
    EXPECT_EQ(ring.size_approx(), expected);
  }
}

TYPED_TEST(RingContract, RejectsZeroAndHugeCapacity) {
  using Ring = typename TypeParam::template type<std::uint64_t>;
  for (const std::size_t bad : {std::size_t{0}, detail::kMaxRingCapacity + 1, ~std::size_t{0}}) {
    try {
      Ring ring(bad);
      ADD_FAILURE() << "capacity " << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("Ring: capacity"), std::string::npos) << e.what();
    }
  }
}

TYPED_TEST(RingContract, FullAndEmptyEdgesLeaveValuesUntouched) {
  using Ring = typename TypeParam::template type<std::unique_ptr<int>>;
  for (const std::size_t capacity : {std::size_t{1}, std::size_t{4}}) {
    Ring ring(capacity);
    std::unique_ptr<int> out;
    EXPECT_FALSE(ring.try_pop(out));
    EXPECT_EQ(ring.size_approx(), 0U);
    for (std::size_t i = 0; i < capacity; ++i) ASSERT_TRUE(ring.try_push(std::make_unique<int>(static_cast<int>(i))));
    auto extra = std::make_unique<int>(-1);
    EXPECT_FALSE(ring.try_push(std::move(extra)));
    ASSERT_NE(extra, nullptr) << "a refused push must not consume the value";
    EXPECT_EQ(*extra, -1);
    EXPECT_EQ(ring.size_approx(), capacity);
    for (std::size_t i = 0; i < capacity; ++i) {
      ASSERT_TRUE(ring.try_pop(out));
      ASSERT_NE(out, nullptr);
      EXPECT_EQ(*out, static_cast<int>(i));
    }
    EXPECT_FALSE(ring.try_pop(out));
    EXPECT_EQ(*out, static_cast<int>(capacity - 1)) << "a failed pop must not touch out";
    ASSERT_TRUE(ring.try_push(std::move(extra)));  // room again after draining
    EXPECT_EQ(extra, nullptr);
  }
}

TYPED_TEST(RingContract, WrapsAroundManyTimesTheCapacityInOrder) {
  using Ring = typename TypeParam::template type<std::uint64_t>;
  Rng rng(7);
  for (const auto& [mode, capacity] :
       {std::pair{WaitMode::kPark, 1}, std::pair{WaitMode::kPark, 2}, std::pair{WaitMode::kPark, 3},
        std::pair{WaitMode::kSpin, 3}, std::pair{WaitMode::kPark, 8}, std::pair{WaitMode::kPark, 1024},
        std::pair{WaitMode::kSpin, 1024}, std::pair{WaitMode::kParkPortable, 3}}) {
    Ring ring(static_cast<std::size_t>(capacity), mode);
    ASSERT_EQ(ring.wait_mode(), mode);
    const std::size_t total = 200 * ring.capacity();
    std::uint64_t next_in = 0;
    std::uint64_t next_out = 0;
    while (next_out < total) {
      // Random bursts of pushes and pops, so head and tail cross the wrap point at every offset.
      const std::uint64_t pushes = rng.uniform_below(ring.capacity() + 1);
      for (std::uint64_t i = 0; i < pushes && next_in < total; ++i) {
        if (!ring.try_push(next_in)) break;
        ++next_in;
      }
      const std::uint64_t pops = rng.uniform_below(ring.capacity() + 1);
      for (std::uint64_t i = 0; i < pops; ++i) {
        std::uint64_t v = 0;
        if (!ring.try_pop(v)) break;
        ASSERT_EQ(v, next_out) << "capacity " << capacity;
        ++next_out;
      }
      ASSERT_EQ(ring.size_approx(), next_in - next_out);
    }
  }
}

template <typename Ring, typename Make>
void check_batches_across_wrap(Make make, WaitMode mode) {
  using T = typename Ring::value_type;
  Ring ring(8, mode);
  // Move head and tail to 5, so that a batch of 7 occupies slots 5, 6, 7, 0, 1, 2, 3.
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(ring.try_push(make(1000 + i)));
  std::vector<T> sink(5);
  ASSERT_EQ(ring.try_pop_batch(std::span<T>(sink)), 5U);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(sink[i], make(1000 + i));

  std::vector<T> in;
  for (int i = 0; i < 10; ++i) in.push_back(make(i));
  ASSERT_EQ(ring.try_push_batch(std::span<T>(in).first(7)), 7U);
  // Only one more fits; the rest of the span stays with the caller, untouched.
  ASSERT_EQ(ring.try_push_batch(std::span<T>(in).subspan(7)), 1U);
  EXPECT_EQ(in[8], make(8));
  EXPECT_EQ(in[9], make(9));
  EXPECT_EQ(ring.try_push_batch(std::span<T>(in).subspan(8)), 0U);
  EXPECT_EQ(ring.size_approx(), 8U);

  std::vector<T> out(3);
  ASSERT_EQ(ring.try_pop_batch(std::span<T>(out)), 3U);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(out[i], make(i));
  out.assign(10, T{});
  ASSERT_EQ(ring.try_pop_batch(std::span<T>(out)), 5U);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(out[i], make(3 + i));
  EXPECT_EQ(out[5], T{}) << "slots past the popped count stay as they were";
  EXPECT_EQ(ring.try_pop_batch(std::span<T>(out)), 0U);
  EXPECT_EQ(ring.try_push_batch(std::span<T>()), 0U);
}

TYPED_TEST(RingContract, BatchesCrossTheWrapPointTriviallyCopyable) {
  for (const WaitMode mode : kModes) {
    check_batches_across_wrap<typename TypeParam::template type<std::uint64_t>>(
        [](int i) { return static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL; }, mode);
  }
}

TYPED_TEST(RingContract, BatchesCrossTheWrapPointStrings) {
  // Long enough to live on the heap: a shallow copy or a missed destructor shows under ASan.
  for (const WaitMode mode : kModes) {
    check_batches_across_wrap<typename TypeParam::template type<std::string>>(
        [](int i) { return "frame-" + std::to_string(i) + std::string(40, static_cast<char>('a' + i % 26)); }, mode);
  }
}

TYPED_TEST(RingContract, DestroysItemsLeftInside) {
  using Ring = typename TypeParam::template type<Counted>;
  ASSERT_EQ(Counted::live.load(), 0);
  {
    Ring ring(4);
    for (int round = 0; round < 3; ++round) {  // leave items across the wrap point
      ASSERT_TRUE(ring.try_push(Counted(1)));
      ASSERT_TRUE(ring.try_push(Counted(2)));
      Counted out;
      ASSERT_TRUE(ring.try_pop(out));
    }
    std::vector<Counted> batch;
    batch.emplace_back(7);
    EXPECT_EQ(ring.try_push_batch(std::span<Counted>(batch)), 1U);
    EXPECT_EQ(Counted::live.load(), 1 + 4);  // the moved-from batch element + 4 inside
  }
  EXPECT_EQ(Counted::live.load(), 0);
  {
    typename TypeParam::template type<std::unique_ptr<std::string>> ring(3);
    for (int i = 0; i < 4; ++i) ring.try_push(std::make_unique<std::string>(100, 'x'));  // LSan: freed by ~Ring
  }
}

TYPED_TEST(RingContract, CloseRefusesPushesButDrainsWhatIsInside) {
  using Ring = typename TypeParam::template type<std::string>;
  for (const WaitMode mode : kModes) {
    Ring ring(4, mode);
    ASSERT_TRUE(ring.push(std::string("a")));
    ASSERT_TRUE(ring.try_push(std::string("b")));
    EXPECT_FALSE(ring.is_closed());
    ring.close();
    ring.close();  // idempotent
    EXPECT_TRUE(ring.is_closed());
    std::string value = "kept";
    EXPECT_FALSE(ring.try_push(std::move(value)));
    EXPECT_FALSE(ring.push(std::move(value)));
    EXPECT_EQ(value, "kept");
    std::vector<std::string> batch{"c"};
    EXPECT_EQ(ring.try_push_batch(std::span<std::string>(batch)), 0U);
    std::string out;
    ASSERT_TRUE(ring.pop(out));
    EXPECT_EQ(out, "a");
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, "b");
    EXPECT_FALSE(ring.pop(out)) << "closed and empty";
    EXPECT_FALSE(ring.pop(out));
  }
}

TYPED_TEST(RingContract, CopyPushLeavesTheSourceAlone) {
  using Ring = typename TypeParam::template type<std::string>;
  Ring ring(2);
  const std::string s(64, 'q');
  ASSERT_TRUE(ring.try_push(s));
  ASSERT_TRUE(ring.push(s));
  EXPECT_EQ(s, std::string(64, 'q'));
  std::string out;
  ASSERT_TRUE(ring.try_pop(out));
  EXPECT_EQ(out, s);
}

}  // namespace
}  // namespace xacktr::rings
