// XXH3-64 built for AVX2 (this file alone is compiled with -mavx2): the
// checksum of formats/cache.cpp calls it on processors that have AVX2. XXH3's
// value does not depend on the instruction set it is computed with; only its
// speed does (an 18 MB cache: 1.3 ms with SSE2, 0.6 ms with AVX2 on the
// project's machine, bench/README.md "online").
#if defined(__AVX2__)
#define XXH_INLINE_ALL
#define XXH_VECTOR XXH_AVX2
#include <xxhash.h>

#include <cstddef>
#include <cstdint>

namespace teamgrasp::formats::cache::detail {

std::uint64_t checksum_avx2(const void* data, std::size_t size, std::uint64_t seed) {
  return XXH3_64bits_withSeed(data, size, seed);
}

}  // namespace teamgrasp::formats::cache::detail
#endif
