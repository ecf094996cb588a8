// The AVX-512 kernels of Arc*: the arc lengths of the small and large circles, and the per-event loop
// of process_range() that uses them (ArcStarDetector::detect_block_avx512). Each must equal its plain
// C++ twin (arc_length_doubled() in arc_star.hpp; ArcStarDetector::detect_block_scalar in arc_star.cpp)
// (tests/unit/frontend_arc_star_kernel_test.cpp).
#include <algorithm>
#include <array>

// GCC 12's unmasked AVX-512 intrinsics start from a self-initialised "undefined" vector, which
// -Wmaybe-uninitialized reports at the header line once inlined here (a false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include "esvo/common/isa.hpp"
#include "esvo/frontend/arc_star.hpp"

namespace esvo::frontend {

// ---------------------------------------------------------------------------------------------------
// The branch-free arc length (AVX-512). The walk of arc_length_doubled() costs one unpredictable
// branch per step (both frontiers, 15 and 19 steps). The same size follows from three facts, each
// checked against arc_length_doubled() on random circles with many ties (unit tests):
//  1. Rotate the circle so that lane 0 is k (the first newest value); lane l = v[(k + l) mod N].
//     The right frontier visits lanes 1, 2, ..., the left one N-1, N-2, ... . With P_l = min(lanes
//     1..l) and Q_l = min(lanes l..N-1) (the running minima of the two sides), the greedy choice
//     "right if its value > left's" takes the same side as "right if P > Q" at every step (by
//     induction: every taken right value > min(Q, left head), every taken left value >= min(P, right
//     head)). So the walk is the merge of two non-increasing key sequences, ties to the left.
//  2. The frontiers meet at g = the first lane of the oldest value: lanes 1..g-1 are taken from the
//     right (key P), lanes g..N-1 from the left (key Q). The step of every lane is its rank in the
//     order (key descending; on equal keys left before right, the left ones by decreasing lane, the
//     right ones by increasing lane) -- a sort of a bitonic sequence (increasing then decreasing in
//     the packed form below), done by a bitonic merge network.
//  3. side_min at a step is the key of the value taken, and the keys fall step by step, so seg_min is
//     the key of the last accepted step: S = K[m-1]; for it >= m: if value[it] >= S: size = it + 1,
//     S = K[it]. A chain of cmov, no branch.
// The values are turned into ages t - value (non-negative, newer = smaller) clamped to 2^31 - 1, which
// keeps every comparison if all values are within 2^31 - 2 ticks of t or are kLongAgo (else -1: the
// caller walks). A lane is packed as (key age << 32) | (tie rank << 5 or 4) | lane: sorting these int64
// ascending gives the steps.
namespace {

constexpr std::int64_t kAgeLimit = (std::int64_t{1} << 31) - 1;

// Running max over the 8 lanes upwards (lane i = max of lanes 0..i) / downwards (lanes i..7).
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i prefix_max8(__m512i x) {
  x = _mm512_mask_max_epi64(x, 0xFE, x, _mm512_alignr_epi64(x, x, 7));
  x = _mm512_mask_max_epi64(x, 0xFC, x, _mm512_alignr_epi64(x, x, 6));
  return _mm512_mask_max_epi64(x, 0xF0, x, _mm512_alignr_epi64(x, x, 4));
}
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i suffix_max8(__m512i x) {
  x = _mm512_mask_max_epi64(x, 0x7F, x, _mm512_alignr_epi64(x, x, 1));
  x = _mm512_mask_max_epi64(x, 0x3F, x, _mm512_alignr_epi64(x, x, 2));
  return _mm512_mask_max_epi64(x, 0x0F, x, _mm512_alignr_epi64(x, x, 4));
}
// The last three stages (distances 4, 2, 1) of an ascending bitonic merge inside one register.
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i bitonic_clean8(__m512i c) {
  __m512i s = _mm512_shuffle_i64x2(c, c, _MM_SHUFFLE(1, 0, 3, 2));
  c = _mm512_mask_blend_epi64(0xF0, _mm512_min_epi64(c, s), _mm512_max_epi64(c, s));
  s = _mm512_permutex_epi64(c, _MM_SHUFFLE(1, 0, 3, 2));
  c = _mm512_mask_blend_epi64(0xCC, _mm512_min_epi64(c, s), _mm512_max_epi64(c, s));
  s = _mm512_permutex_epi64(c, _MM_SHUFFLE(2, 3, 0, 1));
  return _mm512_mask_blend_epi64(0xAA, _mm512_min_epi64(c, s), _mm512_max_epi64(c, s));
}
// Broadcast of the minimum over all lanes.
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i all_min(__m512i m) {
  m = _mm512_min_epi64(m, _mm512_shuffle_i64x2(m, m, _MM_SHUFFLE(1, 0, 3, 2)));
  m = _mm512_min_epi64(m, _mm512_shuffle_i64x2(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
  return _mm512_min_epi64(m, _mm512_permutex_epi64(m, _MM_SHUFFLE(2, 3, 0, 1)));
}
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline unsigned lanes_of(__mmask8 m, int shift) {
  return static_cast<unsigned>(m) << shift;
}
// Lanes (in_range(t - v) || v == kLongAgo) for all lanes of `care`: whether the age mapping is exact.
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline bool ages_exact(__m512i v, __m512i d, __mmask8 care) {
  const __mmask8 out = _mm512_mask_cmpgt_epu64_mask(care, _mm512_add_epi64(d, _mm512_set1_epi64(kAgeLimit)),
                                                    _mm512_set1_epi64(2 * kAgeLimit - 1));
  return (out & ~_mm512_cmpeq_epi64_mask(v, _mm512_set1_epi64(kLongAgo))) == 0;
}
// The cmov chain of fact 3 on steps [first, last) (K, E indexed by step + offset).
[[gnu::always_inline]] inline int accept_chain(const std::int64_t* K, const std::int64_t* E, int first, int last) {
  std::int64_t s = K[first - 1];
  std::int64_t size = first;
#pragma GCC unroll 20
  for (int it = first; it < last; ++it) {
    const std::int64_t n = it + 1;
    // An asm cmov: GCC turned the equivalent ?: into branches (the very mispredictions avoided here).
    asm("cmpq %[s], %[e]\n\tcmovleq %[k], %[s]\n\tcmovleq %[n], %[z]"
        : [s] "+r"(s), [z] "+r"(size)
        : [e] "m"(E[it]), [k] "m"(K[it]), [n] "r"(n)
        : "cc");
  }
  return static_cast<int>(size);
}

[[ESVO_TARGET_AVX512, gnu::always_inline]] inline int arc_small_avx512(__m512i v0, __m512i v1, std::int64_t t) {
  const __m512i tv = _mm512_set1_epi64(t);
  const __m512i lim = _mm512_set1_epi64(kAgeLimit);
  const __m512i d0 = _mm512_sub_epi64(tv, v0), d1 = _mm512_sub_epi64(tv, v1);
  if (!ages_exact(v0, d0, 0xFF) || !ages_exact(v1, d1, 0xFF)) [[unlikely]]
    return -1;
  const __m512i a0 = _mm512_min_epi64(d0, lim), a1 = _mm512_min_epi64(d1, lim);
  // k = the first lane of the smallest age; rotate it to lane 0.
  const __m512i mn = all_min(_mm512_min_epi64(a0, a1));
  const int k =
      __builtin_ctz(lanes_of(_mm512_cmpeq_epi64_mask(a0, mn), 0) | lanes_of(_mm512_cmpeq_epi64_mask(a1, mn), 8));
  const __m512i i0 = _mm512_add_epi64(_mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0), _mm512_set1_epi64(k));
  const __m512i i1 = _mm512_add_epi64(i0, _mm512_set1_epi64(8));
  const __m512i r0 = _mm512_permutex2var_epi64(a0, i0, a1), r1 = _mm512_permutex2var_epi64(a0, i1, a1);
  // Keys (ages: running max): P from lane 1 up, Q from lane 15 down. Lane 0 (the smallest) changes no P.
  const __m512i p0 = prefix_max8(r0);
  const __m512i p1 = _mm512_max_epi64(prefix_max8(r1), _mm512_permutexvar_epi64(_mm512_set1_epi64(7), p0));
  const __m512i q1 = suffix_max8(r1);
  const __m512i q0 = _mm512_max_epi64(suffix_max8(r0), _mm512_permutexvar_epi64(_mm512_setzero_si512(), q1));
  // g = the first lane >= 1 of the largest age (= p1 lane 7).
  const __m512i g = _mm512_permutexvar_epi64(_mm512_set1_epi64(7), p1);
  const int g1 =
      __builtin_ctz((lanes_of(_mm512_cmpeq_epi64_mask(r0, g), 0) | lanes_of(_mm512_cmpeq_epi64_mask(r1, g), 8)) & ~1u);
  const unsigned right = (1u << g1) - 1u;  // lanes taken by the right frontier (and lane 0)
  const auto m0 = static_cast<__mmask8>(right), m1 = static_cast<__mmask8>(right >> 8);
  // Tie rank: left lanes l -> 16 - l (1..15), right lanes l -> 16 + l (17..31), lane 0 -> 0.
#define ESVO_R(l) ((l) == 0 ? 0 : ((16 + (l)) << 4) | (l))
#define ESVO_L(l) (((16 - (l)) << 4) | (l))
  const __m512i rr0 =
      _mm512_set_epi64(ESVO_R(7), ESVO_R(6), ESVO_R(5), ESVO_R(4), ESVO_R(3), ESVO_R(2), ESVO_R(1), ESVO_R(0));
  const __m512i rr1 =
      _mm512_set_epi64(ESVO_R(15), ESVO_R(14), ESVO_R(13), ESVO_R(12), ESVO_R(11), ESVO_R(10), ESVO_R(9), ESVO_R(8));
  const __m512i ll0 =
      _mm512_set_epi64(ESVO_L(7), ESVO_L(6), ESVO_L(5), ESVO_L(4), ESVO_L(3), ESVO_L(2), ESVO_L(1), ESVO_L(0));
  const __m512i ll1 =
      _mm512_set_epi64(ESVO_L(15), ESVO_L(14), ESVO_L(13), ESVO_L(12), ESVO_L(11), ESVO_L(10), ESVO_L(9), ESVO_L(8));
#undef ESVO_R
#undef ESVO_L
  const __m512i c0 = _mm512_or_si512(_mm512_slli_epi64(_mm512_mask_blend_epi64(m0, q0, p0), 32),
                                     _mm512_mask_blend_epi64(m0, ll0, rr0));
  const __m512i c1 = _mm512_or_si512(_mm512_slli_epi64(_mm512_mask_blend_epi64(m1, q1, p1), 32),
                                     _mm512_mask_blend_epi64(m1, ll1, rr1));
  const __m512i s0 = bitonic_clean8(_mm512_min_epi64(c0, c1));
  const __m512i s1 = bitonic_clean8(_mm512_max_epi64(c0, c1));
  const __m512i lane_mask = _mm512_set1_epi64(15);
  alignas(64) std::int64_t keys[16];
  alignas(64) std::int64_t ages[16];
  _mm512_store_si512(keys, _mm512_srai_epi64(s0, 32));
  _mm512_store_si512(keys + 8, _mm512_srai_epi64(s1, 32));
  _mm512_store_si512(ages, _mm512_permutex2var_epi64(r0, _mm512_and_si512(s0, lane_mask), r1));
  _mm512_store_si512(ages + 8, _mm512_permutex2var_epi64(r0, _mm512_and_si512(s1, lane_mask), r1));
  return accept_chain(keys, ages, 3, kSmallCircleSize);
}

// The 8 values ref[d[0..7]] in one register from scalar loads (which forward from the map stores still
// in flight; a gather or a vector load of a stored copy would wait for them to reach the cache).
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i load8(const std::int64_t* ref, const std::ptrdiff_t* d) {
  const __m128i a = _mm_insert_epi64(_mm_cvtsi64_si128(ref[d[0]]), ref[d[1]], 1);
  const __m128i b = _mm_insert_epi64(_mm_cvtsi64_si128(ref[d[2]]), ref[d[3]], 1);
  const __m128i c = _mm_insert_epi64(_mm_cvtsi64_si128(ref[d[4]]), ref[d[5]], 1);
  const __m128i e = _mm_insert_epi64(_mm_cvtsi64_si128(ref[d[6]]), ref[d[7]], 1);
  const __m256i lo = _mm256_inserti128_si256(_mm256_castsi128_si256(a), b, 1);
  const __m256i hi = _mm256_inserti128_si256(_mm256_castsi128_si256(c), e, 1);
  return _mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1);
}

// The 4 values ref[d[0..3]].
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m256i load4(const std::int64_t* ref, const std::ptrdiff_t* d) {
  const __m128i a = _mm_insert_epi64(_mm_cvtsi64_si128(ref[d[0]]), ref[d[1]], 1);
  const __m128i b = _mm_insert_epi64(_mm_cvtsi64_si128(ref[d[2]]), ref[d[3]], 1);
  return _mm256_inserti128_si256(_mm256_castsi128_si256(a), b, 1);
}

// Lanes l = 0..7 of the 20-lane circle (a0, a1, a2 lanes 0..3) at (first + l) mod 20, first < 40.
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i rotate20(__m512i a0, __m512i a1, __m512i a2, int first) {
  __m512i idx = _mm512_add_epi64(_mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0), _mm512_set1_epi64(first));
  const __m512i twenty = _mm512_set1_epi64(20);
  idx = _mm512_mask_sub_epi64(idx, _mm512_cmpge_epi64_mask(idx, twenty), idx, twenty);
  idx = _mm512_mask_sub_epi64(idx, _mm512_cmpge_epi64_mask(idx, twenty), idx, twenty);
  const __m512i lo = _mm512_permutex2var_epi64(a0, idx, a1);
  return _mm512_mask_permutexvar_epi64(lo, _mm512_cmpge_epi64_mask(idx, _mm512_set1_epi64(16)), idx, a2);
}

// 20 lanes in three registers (lanes 20..23 unused) and a 32-lane bitonic merge (lanes 20..31 padded
// with INT64_MIN, which keeps the sequence bitonic and sorts them first: steps = sorted lanes 12..31).
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline int arc_large_avx512(__m512i v0, __m512i v1, __m512i v2,
                                                                       std::int64_t t) {
  const __m512i tv = _mm512_set1_epi64(t);
  const __m512i lim = _mm512_set1_epi64(kAgeLimit);
  const __m512i d0 = _mm512_sub_epi64(tv, v0), d1 = _mm512_sub_epi64(tv, v1), d2 = _mm512_sub_epi64(tv, v2);
  if (!ages_exact(v0, d0, 0xFF) || !ages_exact(v1, d1, 0xFF) || !ages_exact(v2, d2, 0x0F)) [[unlikely]]
    return -1;
  const __m512i a0 = _mm512_min_epi64(d0, lim), a1 = _mm512_min_epi64(d1, lim);
  const __m512i a2 = _mm512_mask_min_epi64(lim, 0x0F, d2, lim);  // lanes 20..23: neutral
  const __m512i mn = all_min(_mm512_min_epi64(_mm512_min_epi64(a0, a1), a2));
  const int k =
      __builtin_ctz(lanes_of(_mm512_cmpeq_epi64_mask(a0, mn), 0) | lanes_of(_mm512_cmpeq_epi64_mask(a1, mn), 8) |
                    lanes_of(_mm512_mask_cmpeq_epi64_mask(0x0F, a2, mn), 16));
  // Rotation: lane l <- (k + l) mod 20, from a0/a1 (indices < 16) or a2 (16..19).
  const __m512i nil = _mm512_set1_epi64(std::numeric_limits<std::int64_t>::min());
  const __m512i r0 = rotate20(a0, a1, a2, k);
  const __m512i r1 = rotate20(a0, a1, a2, k + 8);
  const __m512i r2 = _mm512_mask_mov_epi64(nil, 0x0F, rotate20(a0, a1, a2, k + 16));
  const __m512i seven = _mm512_set1_epi64(7), zero = _mm512_setzero_si512();
  const __m512i p0 = prefix_max8(r0);
  const __m512i p1 = _mm512_max_epi64(prefix_max8(r1), _mm512_permutexvar_epi64(seven, p0));
  const __m512i p2 = _mm512_max_epi64(prefix_max8(r2), _mm512_permutexvar_epi64(seven, p1));
  const __m512i q2 = suffix_max8(r2);
  const __m512i q1 = _mm512_max_epi64(suffix_max8(r1), _mm512_permutexvar_epi64(zero, q2));
  const __m512i q0 = _mm512_max_epi64(suffix_max8(r0), _mm512_permutexvar_epi64(zero, q1));
  const __m512i g = _mm512_permutexvar_epi64(_mm512_set1_epi64(3), p2);
  const int g1 =
      __builtin_ctz((lanes_of(_mm512_cmpeq_epi64_mask(r0, g), 0) | lanes_of(_mm512_cmpeq_epi64_mask(r1, g), 8) |
                     lanes_of(_mm512_mask_cmpeq_epi64_mask(0x0F, r2, g), 16)) &
                    ~1u);
  const unsigned right = (1u << g1) - 1u;
  const auto m0 = static_cast<__mmask8>(right), m1 = static_cast<__mmask8>(right >> 8),
             m2 = static_cast<__mmask8>(right >> 16);
#define ESVO_R(l) ((l) == 0 ? 0 : ((20 + (l)) << 5) | (l))
#define ESVO_L(l) (((20 - (l)) << 5) | (l))
  const __m512i rr0 =
      _mm512_set_epi64(ESVO_R(7), ESVO_R(6), ESVO_R(5), ESVO_R(4), ESVO_R(3), ESVO_R(2), ESVO_R(1), ESVO_R(0));
  const __m512i rr1 =
      _mm512_set_epi64(ESVO_R(15), ESVO_R(14), ESVO_R(13), ESVO_R(12), ESVO_R(11), ESVO_R(10), ESVO_R(9), ESVO_R(8));
  const __m512i rr2 = _mm512_set_epi64(0, 0, 0, 0, ESVO_R(19), ESVO_R(18), ESVO_R(17), ESVO_R(16));
  const __m512i ll0 =
      _mm512_set_epi64(ESVO_L(7), ESVO_L(6), ESVO_L(5), ESVO_L(4), ESVO_L(3), ESVO_L(2), ESVO_L(1), ESVO_L(0));
  const __m512i ll1 =
      _mm512_set_epi64(ESVO_L(15), ESVO_L(14), ESVO_L(13), ESVO_L(12), ESVO_L(11), ESVO_L(10), ESVO_L(9), ESVO_L(8));
  const __m512i ll2 = _mm512_set_epi64(0, 0, 0, 0, ESVO_L(19), ESVO_L(18), ESVO_L(17), ESVO_L(16));
#undef ESVO_R
#undef ESVO_L
  __m512i c0 = _mm512_or_si512(_mm512_slli_epi64(_mm512_mask_blend_epi64(m0, q0, p0), 32),
                               _mm512_mask_blend_epi64(m0, ll0, rr0));
  __m512i c1 = _mm512_or_si512(_mm512_slli_epi64(_mm512_mask_blend_epi64(m1, q1, p1), 32),
                               _mm512_mask_blend_epi64(m1, ll1, rr1));
  __m512i c2 = _mm512_mask_mov_epi64(nil, 0x0F,
                                     _mm512_or_si512(_mm512_slli_epi64(_mm512_mask_blend_epi64(m2, q2, p2), 32),
                                                     _mm512_mask_blend_epi64(m2, ll2, rr2)));
  // Distance 16 (c3 = all padding: c1 vs c3 leaves c1 and moves nothing), then distance 8.
  __m512i c3 = _mm512_max_epi64(c1, nil);
  c1 = nil;
  __m512i lo = _mm512_min_epi64(c0, c2);
  c2 = _mm512_max_epi64(c0, c2);
  c0 = lo;
  c1 = _mm512_max_epi64(c0, c1);  // c0 vs c1 (= padding): c1 takes c0, c0 becomes padding (not needed)
  lo = _mm512_min_epi64(c2, c3);
  c3 = _mm512_max_epi64(c2, c3);
  c2 = lo;
  c1 = bitonic_clean8(c1);
  c2 = bitonic_clean8(c2);
  c3 = bitonic_clean8(c3);
  // Sorted lanes 12..31 = steps 0..19: c1 lanes 4..7 = steps 0..3, c2 = steps 4..11, c3 = steps 12..19.
  const __m512i lane_mask = _mm512_set1_epi64(31), sixteen = _mm512_set1_epi64(16);
  const __m512i l2 = _mm512_and_si512(c2, lane_mask), l3 = _mm512_and_si512(c3, lane_mask);
  const __m512i e2 = _mm512_mask_permutexvar_epi64(_mm512_permutex2var_epi64(r0, l2, r1),
                                                   _mm512_cmpge_epi64_mask(l2, sixteen), l2, r2);
  const __m512i e3 = _mm512_mask_permutexvar_epi64(_mm512_permutex2var_epi64(r0, l3, r1),
                                                   _mm512_cmpge_epi64_mask(l3, sixteen), l3, r2);
  alignas(64) std::int64_t keys[24];  // index = step + 4
  alignas(64) std::int64_t ages[24];
  _mm512_store_si512(keys, _mm512_srai_epi64(c1, 32));
  _mm512_store_si512(keys + 8, _mm512_srai_epi64(c2, 32));
  _mm512_store_si512(keys + 16, _mm512_srai_epi64(c3, 32));
  _mm512_store_si512(ages + 8, e2);
  _mm512_store_si512(ages + 16, e3);
  return accept_chain(keys + 4, ages + 4, 4, kLargeCircleSize);
}

// ---------------------------------------------------------------------------------------------------
// The same kernels on 16 x int32 lanes. The ages (clamped to kSmall32Limit / kLarge32Limit, exact
// under the same condition as above with these limits) are narrowed to int32, and a lane is packed as
// (key age << 5 or 6) | code with code = 0 for lane 0, N - l for the left lanes, N + l for the right
// ones: the same order as the int64 packing, and |code - N| mod N is the lane. -1 where these limits
// do not hold (the caller then runs the int64 kernels, which accept ages up to 2^31 - 2).
constexpr std::int64_t kSmall32Limit = (std::int64_t{1} << 26) - 1;  // key << 5 fits an int32
constexpr std::int64_t kLarge32Limit = (std::int64_t{1} << 25) - 1;  // key << 6 fits an int32

// Whether every lane of `care` is kLongAgo or has an age d in [-limit, limit - 1].
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __mmask8 ages_out(__m512i v, __m512i d, __mmask8 care,
                                                                    std::int64_t limit) {
  const __mmask8 out = _mm512_mask_cmpgt_epu64_mask(care, _mm512_add_epi64(d, _mm512_set1_epi64(limit)),
                                                    _mm512_set1_epi64(2 * limit - 1));
  return out & ~_mm512_cmpeq_epi64_mask(v, _mm512_set1_epi64(kLongAgo));
}
// The low halves of the 16 int64 lanes of a (lanes 0..7) and b (lanes 8..15).
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i narrow16(__m512i a, __m512i b) {
  const __m512i even = _mm512_set_epi32(30, 28, 26, 24, 22, 20, 18, 16, 14, 12, 10, 8, 6, 4, 2, 0);
  return _mm512_permutex2var_epi32(a, even, b);
}
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i prefix_max16(__m512i x) {
  x = _mm512_mask_max_epi32(x, 0xFFFE, x, _mm512_alignr_epi32(x, x, 15));
  x = _mm512_mask_max_epi32(x, 0xFFFC, x, _mm512_alignr_epi32(x, x, 14));
  x = _mm512_mask_max_epi32(x, 0xFFF0, x, _mm512_alignr_epi32(x, x, 12));
  return _mm512_mask_max_epi32(x, 0xFF00, x, _mm512_alignr_epi32(x, x, 8));
}
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i suffix_max16(__m512i x) {
  x = _mm512_mask_max_epi32(x, 0x7FFF, x, _mm512_alignr_epi32(x, x, 1));
  x = _mm512_mask_max_epi32(x, 0x3FFF, x, _mm512_alignr_epi32(x, x, 2));
  x = _mm512_mask_max_epi32(x, 0x0FFF, x, _mm512_alignr_epi32(x, x, 4));
  return _mm512_mask_max_epi32(x, 0x00FF, x, _mm512_alignr_epi32(x, x, 8));
}
// An ascending bitonic merge of 16 lanes (distances 8, 4, 2, 1).
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i bitonic_clean16(__m512i c) {
  __m512i s = _mm512_shuffle_i64x2(c, c, _MM_SHUFFLE(1, 0, 3, 2));
  c = _mm512_mask_max_epi32(_mm512_min_epi32(c, s), 0xFF00, c, s);
  s = _mm512_shuffle_i64x2(c, c, _MM_SHUFFLE(2, 3, 0, 1));
  c = _mm512_mask_max_epi32(_mm512_min_epi32(c, s), 0xF0F0, c, s);
  s = _mm512_shuffle_epi32(c, _MM_PERM_BADC);
  c = _mm512_mask_max_epi32(_mm512_min_epi32(c, s), 0xCCCC, c, s);
  s = _mm512_shuffle_epi32(c, _MM_PERM_CDAB);
  return _mm512_mask_max_epi32(_mm512_min_epi32(c, s), 0xAAAA, c, s);
}
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __m512i all_min16(__m512i m) {
  m = _mm512_min_epi32(m, _mm512_shuffle_i64x2(m, m, _MM_SHUFFLE(1, 0, 3, 2)));
  m = _mm512_min_epi32(m, _mm512_shuffle_i64x2(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
  m = _mm512_min_epi32(m, _mm512_shuffle_epi32(m, _MM_PERM_BADC));
  return _mm512_min_epi32(m, _mm512_shuffle_epi32(m, _MM_PERM_CDAB));
}
// accept_chain() on int32: s = the key of step first - 1, steps first .. first + count - 1 at K[0..].
[[gnu::always_inline]] inline int accept_chain32(std::int32_t s, const std::int32_t* K, const std::int32_t* E,
                                                 int first, int count) {
  int size = first;
#pragma GCC unroll 16
  for (int i = 0; i < count; ++i) {
    const int n = first + i + 1;
    asm("cmpl %[s], %[e]\n\tcmovle %[k], %[s]\n\tcmovle %[n], %[z]"
        : [s] "+r"(s), [z] "+r"(size)
        : [e] "m"(E[i]), [k] "m"(K[i]), [n] "r"(n)
        : "cc");
  }
  return size;
}

[[ESVO_TARGET_AVX512, gnu::always_inline]] inline int arc_small32_avx512(__m512i v0, __m512i v1, std::int64_t t) {
  const __m512i tv = _mm512_set1_epi64(t);
  const __m512i lim = _mm512_set1_epi64(kSmall32Limit);
  const __m512i d0 = _mm512_sub_epi64(tv, v0), d1 = _mm512_sub_epi64(tv, v1);
  if ((ages_out(v0, d0, 0xFF, kSmall32Limit) | ages_out(v1, d1, 0xFF, kSmall32Limit)) != 0) [[unlikely]]
    return -1;
  const __m512i a = narrow16(_mm512_min_epi64(d0, lim), _mm512_min_epi64(d1, lim));
  // The minimum of (age << 4) | lane in every lane: k = its low 4 bits, and as the permutation index
  // iota + it selects lane (l + k) mod 16 (vpermd reads the low 4 bits only).
  const __m512i iota = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i mk = all_min16(_mm512_or_si512(_mm512_slli_epi32(a, 4), iota));
  const __m512i r = _mm512_permutexvar_epi32(_mm512_add_epi32(iota, mk), a);
  const __m512i p = prefix_max16(r), q = suffix_max16(r);
  // g = the first lane >= 1 of the largest age: the right frontier takes lane 0 and the lanes whose
  // running max is still below the largest age.
  const __m512i g = _mm512_permutexvar_epi32(_mm512_set1_epi32(15), p);
  const __mmask16 right = _mm512_cmplt_epi32_mask(p, g) | 1;
#define ESVO_R(l) ((l) == 0 ? 0 : 16 + (l))
#define ESVO_L(l) (16 - (l))
  const __m512i rr =
      _mm512_set_epi32(ESVO_R(15), ESVO_R(14), ESVO_R(13), ESVO_R(12), ESVO_R(11), ESVO_R(10), ESVO_R(9), ESVO_R(8),
                       ESVO_R(7), ESVO_R(6), ESVO_R(5), ESVO_R(4), ESVO_R(3), ESVO_R(2), ESVO_R(1), ESVO_R(0));
  const __m512i ll =
      _mm512_set_epi32(ESVO_L(15), ESVO_L(14), ESVO_L(13), ESVO_L(12), ESVO_L(11), ESVO_L(10), ESVO_L(9), ESVO_L(8),
                       ESVO_L(7), ESVO_L(6), ESVO_L(5), ESVO_L(4), ESVO_L(3), ESVO_L(2), ESVO_L(1), ESVO_L(0));
#undef ESVO_R
#undef ESVO_L
  const __m512i c = bitonic_clean16(_mm512_or_si512(_mm512_slli_epi32(_mm512_mask_blend_epi32(right, q, p), 5),
                                                    _mm512_mask_blend_epi32(right, ll, rr)));
  const __m512i lanes =
      _mm512_abs_epi32(_mm512_sub_epi32(_mm512_and_si512(c, _mm512_set1_epi32(31)), _mm512_set1_epi32(16)));
  alignas(64) std::int32_t keys[16];
  alignas(64) std::int32_t ages[16];
  _mm512_store_si512(keys, _mm512_srai_epi32(c, 5));
  _mm512_store_si512(ages, _mm512_permutexvar_epi32(lanes, r));  // the index is taken mod 16
  return accept_chain32(keys[2], keys + 3, ages + 3, 3, kSmallCircleSize - 3);
}

// 20 lanes: the circle in lo (lanes 0..15) and hi (lanes 16..19 in its lanes 0..3), a 32-lane bitonic
// merge with lanes 20..31 padded with INT32_MIN: after its first stage the low register holds the 12
// padding lanes and steps 0..3 (only the key of step 3 is needed: its maximum), the high one steps 4..19.
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline __mmask8 ages_out4(__m256i v, __m256i d, std::int64_t limit) {
  const __mmask8 out =
      _mm256_cmpgt_epu64_mask(_mm256_add_epi64(d, _mm256_set1_epi64x(limit)), _mm256_set1_epi64x(2 * limit - 1));
  return out & ~_mm256_cmpeq_epi64_mask(v, _mm256_set1_epi64x(kLongAgo));
}

// Circle lanes 16..19 are in 128-bit registers (one 512-bit operation costs two on some CPUs).
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline int arc_large32_avx512(__m512i v0, __m512i v1, __m256i v2,
                                                                         std::int64_t t) {
  const __m512i tv = _mm512_set1_epi64(t);
  const __m512i lim = _mm512_set1_epi64(kLarge32Limit);
  const __m512i d0 = _mm512_sub_epi64(tv, v0), d1 = _mm512_sub_epi64(tv, v1);
  const __m256i d2 = _mm256_sub_epi64(_mm256_set1_epi64x(t), v2);
  if ((ages_out(v0, d0, 0xFF, kLarge32Limit) | ages_out(v1, d1, 0xFF, kLarge32Limit) |
       ages_out4(v2, d2, kLarge32Limit)) != 0) [[unlikely]]
    return -1;
  const __m512i a = narrow16(_mm512_min_epi64(d0, lim), _mm512_min_epi64(d1, lim));
  const __m128i b =
      _mm256_cvtepi64_epi32(_mm256_min_epi64(d2, _mm256_set1_epi64x(kLarge32Limit)));  // circle lanes 16..19
  // k = the low 5 bits of the minimum of (age << 5) | lane (b repeated in all four 128-bit parts).
  const __m512i iota = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i sixteen = _mm512_set1_epi32(16), twenty = _mm512_set1_epi32(20);
  const __m128i bp = _mm_or_si128(_mm_slli_epi32(b, 5), _mm_set_epi32(19, 18, 17, 16));
  const __m512i mk =
      all_min16(_mm512_min_epi32(_mm512_or_si512(_mm512_slli_epi32(a, 5), iota), _mm512_broadcast_i32x4(bp)));
  const __m512i k = _mm512_and_si512(mk, _mm512_set1_epi32(31));
  // Index c < 16 selects a lane c of a, 16..19 lane c - 16 of b. hx lane 4 = lane 20 = lane 0.
  __m512i i_lo = _mm512_add_epi32(iota, k), i_hi = _mm512_add_epi32(i_lo, sixteen);
  i_lo = _mm512_mask_sub_epi32(i_lo, _mm512_cmpge_epi32_mask(i_lo, twenty), i_lo, twenty);
  i_hi = _mm512_mask_sub_epi32(i_hi, _mm512_cmpge_epi32_mask(i_hi, twenty), i_hi, twenty);  // lanes 0..4 < 40
  const __m512i bz = _mm512_castsi128_si512(b);  // lanes 4..15 never selected
  const __m512i lo = _mm512_permutex2var_epi32(a, i_lo, bz);
  const __m512i hx = _mm512_permutex2var_epi32(a, i_hi, bz);
  const __m128i hi = _mm512_castsi512_si128(hx);
  // Running maxima.
  const __m512i p_lo = prefix_max16(lo);
  __m128i p_hi = _mm_mask_max_epi32(hi, 0xE, hi, _mm_alignr_epi32(hi, hi, 3));
  p_hi = _mm_mask_max_epi32(p_hi, 0xC, p_hi, _mm_alignr_epi32(p_hi, p_hi, 2));
  p_hi = _mm_max_epi32(p_hi, _mm_shuffle_epi32(_mm512_extracti32x4_epi32(p_lo, 3), _MM_SHUFFLE(3, 3, 3, 3)));
  __m128i q_hi = _mm_mask_max_epi32(hi, 0x7, hi, _mm_alignr_epi32(hi, hi, 1));
  q_hi = _mm_mask_max_epi32(q_hi, 0x3, q_hi, _mm_alignr_epi32(q_hi, q_hi, 2));
  const __m512i q_lo = _mm512_max_epi32(suffix_max16(lo), _mm512_broadcastd_epi32(q_hi));
  const __m128i g_x = _mm_shuffle_epi32(p_hi, _MM_SHUFFLE(3, 3, 3, 3));
  const __m512i g = _mm512_broadcastd_epi32(g_x);
  const __mmask16 m_lo = _mm512_cmplt_epi32_mask(p_lo, g) | 1;
  const __mmask8 m_hi = _mm_cmplt_epi32_mask(p_hi, g_x);
#define ESVO_R(l) ((l) == 0 ? 0 : 20 + (l))
#define ESVO_L(l) (20 - (l))
  const __m512i rr_lo =
      _mm512_set_epi32(ESVO_R(15), ESVO_R(14), ESVO_R(13), ESVO_R(12), ESVO_R(11), ESVO_R(10), ESVO_R(9), ESVO_R(8),
                       ESVO_R(7), ESVO_R(6), ESVO_R(5), ESVO_R(4), ESVO_R(3), ESVO_R(2), ESVO_R(1), ESVO_R(0));
  const __m512i ll_lo =
      _mm512_set_epi32(ESVO_L(15), ESVO_L(14), ESVO_L(13), ESVO_L(12), ESVO_L(11), ESVO_L(10), ESVO_L(9), ESVO_L(8),
                       ESVO_L(7), ESVO_L(6), ESVO_L(5), ESVO_L(4), ESVO_L(3), ESVO_L(2), ESVO_L(1), ESVO_L(0));
  const __m128i rr_hi = _mm_set_epi32(ESVO_R(19), ESVO_R(18), ESVO_R(17), ESVO_R(16));
  const __m128i ll_hi = _mm_set_epi32(ESVO_L(19), ESVO_L(18), ESVO_L(17), ESVO_L(16));
#undef ESVO_R
#undef ESVO_L
  const __m512i c_lo = _mm512_or_si512(_mm512_slli_epi32(_mm512_mask_blend_epi32(m_lo, q_lo, p_lo), 6),
                                       _mm512_mask_blend_epi32(m_lo, ll_lo, rr_lo));
  const __m128i c_hi =
      _mm_or_si128(_mm_slli_epi32(_mm_mask_blend_epi32(m_hi, q_hi, p_hi), 6), _mm_mask_blend_epi32(m_hi, ll_hi, rr_hi));
  // The first merge stage against lanes 16..31 (lanes 20..31 padding below everything): the low half
  // gets min(c_lo, c_hi) in lanes 0..3 and padding else (its maximum: the key of step 3), the high
  // half c_lo with lanes 0..3 max(c_lo, c_hi).
  __m128i m3 = _mm_min_epi32(_mm512_castsi512_si128(c_lo), c_hi);
  m3 = _mm_max_epi32(m3, _mm_shuffle_epi32(m3, _MM_SHUFFLE(1, 0, 3, 2)));
  m3 = _mm_max_epi32(m3, _mm_shuffle_epi32(m3, _MM_SHUFFLE(2, 3, 0, 1)));
  const std::int32_t key3 = _mm_cvtsi128_si32(m3) >> 6;
  const __m512i s = bitonic_clean16(_mm512_mask_max_epi32(c_lo, 0x000F, c_lo, _mm512_castsi128_si512(c_hi)));
  const __m512i lanes =
      _mm512_abs_epi32(_mm512_sub_epi32(_mm512_and_si512(s, _mm512_set1_epi32(63)), _mm512_set1_epi32(20)));
  alignas(64) std::int32_t keys[16];  // index = step - 4
  alignas(64) std::int32_t ages[16];
  _mm512_store_si512(keys, _mm512_srai_epi32(s, 6));
  _mm512_store_si512(ages, _mm512_permutex2var_epi32(lo, lanes, hx));
  return accept_chain32(key3, keys, ages, 4, kLargeCircleSize - 4);
}

// The corner test of one event whose t_ref entry is `ref` (written; not near the border): the int32
// kernels if `narrow`, then the int64 ones, then the walk, each only where the one before returns -1.
// `w` is scratch for the walk (2 * kLargeCircleSize values).
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline bool corner_avx512(const std::int64_t* ref, std::int64_t t,
                                                                     bool narrow, const std::ptrdiff_t* small,
                                                                     const std::ptrdiff_t* large, std::int64_t* w) {
  const __m512i s0 = load8(ref, small), s1 = load8(ref, small + 8);
  int size = narrow ? arc_small32_avx512(s0, s1, t) : -1;
  if (size < 0) [[unlikely]]
    size = arc_small_avx512(s0, s1, t);
  if (size < 0) [[unlikely]] {
    for (std::size_t k = 0; k < kSmallCircleSize; ++k) w[k] = w[k + kSmallCircleSize] = ref[small[k]];
    size = arc_length_doubled<kSmallCircleSize, 3>(w);
  }
  if (!arc_length_passes(size, kSmallCircleSize, 3, 6)) return false;
  const __m512i l0 = load8(ref, large), l1 = load8(ref, large + 8);
  const __m256i l2 = load4(ref, large + 16);
  size = narrow ? arc_large32_avx512(l0, l1, l2, t) : -1;
  if (size < 0) [[unlikely]]
    size = arc_large_avx512(l0, l1, _mm512_zextsi256_si512(l2), t);
  if (size < 0) [[unlikely]] {
    for (std::size_t k = 0; k < kLargeCircleSize; ++k) w[k] = w[k + kLargeCircleSize] = ref[large[k]];
    size = arc_length_doubled<kLargeCircleSize, 4>(w);
  }
  return arc_length_passes(size, kLargeCircleSize, 4, 8);
}

}  // namespace

namespace detail {

[[ESVO_TARGET_AVX512]] int arc_length_small_avx512(const std::int64_t* v, std::int64_t t) noexcept {
  return arc_small_avx512(_mm512_loadu_si512(v), _mm512_loadu_si512(v + 8), t);
}
[[ESVO_TARGET_AVX512]] int arc_length_large_avx512(const std::int64_t* w, std::int64_t t) noexcept {
  return arc_large_avx512(_mm512_loadu_si512(w), _mm512_loadu_si512(w + 8), _mm512_maskz_loadu_epi64(0x0F, w + 16), t);
}
[[ESVO_TARGET_AVX512]] int arc_length_small32_avx512(const std::int64_t* v, std::int64_t t) noexcept {
  return arc_small32_avx512(_mm512_loadu_si512(v), _mm512_loadu_si512(v + 8), t);
}
[[ESVO_TARGET_AVX512]] int arc_length_large32_avx512(const std::int64_t* w, std::int64_t t) noexcept {
  return arc_large32_avx512(_mm512_loadu_si512(w), _mm512_loadu_si512(w + 8),
                            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w + 16)), t);
}

}  // namespace detail

// The same loop with the arc lengths of the vector kernels (arc_length_doubled() where they return -1).
[[ESVO_TARGET_AVX512]] std::size_t ArcStarDetector::detect_block_avx512(const EventChunk& chunk, std::size_t begin,
                                                                        std::size_t end, std::size_t prefetch_end,
                                                                        std::size_t* corners, std::size_t* done) {
  const std::int64_t* ts = chunk.t_us.data();
  const std::uint16_t* xs = chunk.x.data();
  const std::uint16_t* ys = chunk.y.data();
  const std::int8_t* ps = chunk.polarity.data();
  std::size_t n = 0;
  alignas(64) std::array<std::int64_t, 2 * kLargeCircleSize> w{};  // a circle, doubled (for the walk)
  // The int32 kernels unless the ticks are so fine (a filter beyond their age range: ns, not us) that
  // they would often return -1 and the int64 ones run anyway (the same sizes either way).
  const bool narrow = filter_ticks_ < kLarge32Limit;
  for (std::size_t i = begin; i < end; ++i) {
    if (i + kPrefetchDistance < prefetch_end) {
      const std::size_t a = i + kPrefetchDistance;
      prefetch(xs[a], ys[a], ps[a] > 0);
    }
    const int x = xs[i];
    const int y = ys[i];
    if (x >= width_ || y >= height_) {
      *done = i;
      return n;
    }
    const std::int64_t t = ts[i];
    const bool positive = ps[i] > 0;
    if (!update(t, x, y, positive) || near_border(x, y)) continue;
    const std::int64_t* ref = t_ref_[positive ? 1 : 0].data() + flat(x, y);
    if (corner_avx512(ref, t, narrow, small_delta_.data(), large_delta_.data(), w.data())) corners[n++] = i;
  }
  *done = end;
  return n;
}

// detect_passed() with the vector arc lengths.
[[ESVO_TARGET_AVX512]] void ArcStarDetector::detect_passed_avx512(const EventChunk& chunk, int polarity,
                                                                  const std::vector<std::uint32_t>& passed,
                                                                  std::vector<std::uint32_t>* corners) {
  std::int64_t* refs = t_ref_[static_cast<std::size_t>(polarity)].data();
  alignas(64) std::array<std::int64_t, 2 * kLargeCircleSize> w{};
  const bool narrow = filter_ticks_ < kLarge32Limit;
  for (std::size_t k = 0; k < passed.size(); ++k) {
    if (k + kPrefetchDistance < passed.size()) {
      const std::uint32_t a = passed[k + kPrefetchDistance];
      prefetch(chunk.x[a], chunk.y[a], polarity == 1);
    }
    const std::uint32_t i = passed[k];
    const int x = chunk.x[i];
    const int y = chunk.y[i];
    const std::int64_t t = chunk.t_us[i];
    std::int64_t* ref = refs + flat(x, y);
    *ref = t;
    if (!near_border(x, y) && corner_avx512(ref, t, narrow, small_delta_.data(), large_delta_.data(), w.data())) {
      corners->push_back(i);
    }
  }
}

}  // namespace esvo::frontend
