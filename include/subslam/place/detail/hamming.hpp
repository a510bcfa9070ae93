#pragma once
// Internals of the vocabulary: Hamming distances on descriptors packed into 64-bit words,
// squared L2 distances on real ones, a content hash for files, and a small deterministic random
// generator for training.
//
// The build must not assume a CPU (no -march=native), yet with a software popcount the descent
// takes 2.5 times as long (0.27 against 0.11 ms per 500 ORB descriptors, k = 10, L = 5). The
// descent is therefore compiled twice, once for the baseline target and once with the `popcnt`
// target attribute, and chosen at run time.

#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define SUBSLAM_PLACE_POPCNT_DISPATCH 1
#define SUBSLAM_PLACE_TARGET_POPCNT __attribute__((target("popcnt")))
#define SUBSLAM_PLACE_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define SUBSLAM_PLACE_POPCNT_DISPATCH 0
#define SUBSLAM_PLACE_TARGET_POPCNT
#define SUBSLAM_PLACE_ALWAYS_INLINE inline
#endif

namespace subslam::detail {

/// Longest descriptor the vocabulary handles, in bytes (1024 bits).
inline constexpr int max_descriptor_bytes = 128;
inline constexpr int max_descriptor_words = max_descriptor_bytes / 8;
/// Longest real descriptor the vocabulary handles, in bytes (1024 floats).
inline constexpr int max_real_descriptor_bytes = 4096;

constexpr int descriptor_words(int bytes) { return (bytes + 7) / 8; }

SUBSLAM_PLACE_ALWAYS_INLINE int popcount64(std::uint64_t x) {
#if defined(__GNUC__)
  // The builtin, not std::popcount: it must expand inside the caller so that a caller compiled
  // for `popcnt` gets the instruction.
  return __builtin_popcountll(x);
#else
  return std::popcount(x);
#endif
}

/// Hamming distance of two descriptors of `Words` 64-bit words (`Words` = 0: `words` at run time).
template <int Words>
SUBSLAM_PLACE_ALWAYS_INLINE int hamming(const std::uint64_t* a, const std::uint64_t* b,
                                        int words) {
  if constexpr (Words > 0) {
    int d = 0;
    for (int i = 0; i < Words; ++i) d += popcount64(a[i] ^ b[i]);
    return d;
  } else {
    int d = 0;
    for (int i = 0; i < words; ++i) d += popcount64(a[i] ^ b[i]);
    return d;
  }
}

/// Squared L2 distance of two rows of `n` floats. Eight partial sums, so that the compiler
/// vectorizes the loop without reassociating (results are the same on every build).
inline float squared_l2(const float* a, const float* b, int n) {
  float s[8] = {};
  int i = 0;
  for (; i + 8 <= n; i += 8)
    for (int k = 0; k < 8; ++k) {
      const float d = a[i + k] - b[i + k];
      s[k] += d * d;
    }
  for (; i < n; ++i) {
    const float d = a[i] - b[i];
    s[0] += d * d;
  }
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
}

inline bool cpu_has_popcnt() {
#if SUBSLAM_PLACE_POPCNT_DISPATCH
  static const bool has = __builtin_cpu_supports("popcnt") != 0;
  return has;
#else
  return false;
#endif
}

/// Set to true to use the baseline-target code even on a CPU with popcnt (tests compare both
/// paths, the benchmark times both).
inline std::atomic<bool>& force_generic_popcount() {
  static std::atomic<bool> force{false};
  return force;
}

/// Copies a descriptor row of `bytes` bytes into zero-padded 64-bit words.
inline void pack_descriptor(const std::uint8_t* row, int bytes, std::uint64_t* out) {
  const int words = descriptor_words(bytes);
  out[words - 1] = 0;
  std::memcpy(out, row, static_cast<std::size_t>(bytes));
}

/// 64-bit content hash (multiply-rotate over 8-byte words, a final avalanche); identifies a
/// vocabulary and detects corrupt files, it is not cryptographic. Streaming: feeding the bytes in
/// pieces gives the same value as feeding them at once.
class ContentHash {
 public:
  void update(const std::uint8_t* data, std::size_t bytes) {
    total_ += bytes;
    while (bytes > 0 && pending_size_ > 0) {
      pending_ |= static_cast<std::uint64_t>(*data++) << (8 * pending_size_);
      --bytes;
      if (++pending_size_ == 8) {
        mix(pending_);
        pending_ = 0;
        pending_size_ = 0;
      }
    }
    for (; bytes >= 8; bytes -= 8, data += 8) {
      std::uint64_t w = 0;
      std::memcpy(&w, data, 8);
      mix(w);
    }
    for (; bytes > 0; --bytes) pending_ |= static_cast<std::uint64_t>(*data++) << (8 * pending_size_++);
  }
  std::uint64_t value() const {
    std::uint64_t h = h_;
    h = std::rotl(h ^ (pending_ * m1), 29) * m2;
    h ^= total_ * m2;
    h ^= h >> 32;
    h *= m1;
    h ^= h >> 29;
    return h;
  }

 private:
  static constexpr std::uint64_t m1 = 0x9e3779b97f4a7c15ULL;
  static constexpr std::uint64_t m2 = 0xd6e8feb86659fd93ULL;
  void mix(std::uint64_t w) { h_ = std::rotl(h_ ^ (w * m1), 29) * m2; }

  std::uint64_t h_ = 0x243f6a8885a308d3ULL;
  std::uint64_t pending_ = 0;
  std::size_t pending_size_ = 0;
  std::size_t total_ = 0;
};

inline std::uint64_t content_hash(const std::uint8_t* data, std::size_t bytes) {
  ContentHash h;
  h.update(data, bytes);
  return h.value();
}

/// SplitMix64: a tiny generator whose sequence is the same on every platform (the standard
/// distributions are not), so that training is reproducible from its seed.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [0, n), n > 0.
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(uniform() * static_cast<double>(n)); }

 private:
  std::uint64_t state_;
};

}  // namespace subslam::detail
