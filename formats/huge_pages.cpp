#include "formats/huge_pages.hpp"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace teamgrasp::formats {

bool heap_on_huge_pages(std::size_t reserve) {
#if defined(__linux__) && defined(__GLIBC__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  constexpr std::uintptr_t kChunkHeader = 2 * sizeof(std::size_t);  // glibc's malloc_chunk: prev_size, size
  if (reserve < 2 * kHuge || reserve > (std::size_t{24} << 20)) return false;
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);  // the reserve is never given back
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);  // the maximum glibc takes: big blocks from the heap too
  ::mallopt(M_ARENA_MAX, 1);
  // Grow the heap by `reserve` and give it back to the top chunk: the top
  // then starts where `big` did and ends past big + reserve, and only the
  // chunk headers at those two ends have been written.
  char* big = static_cast<char*>(std::malloc(reserve));
  if (!big) return false;
  void* const brk_now = ::sbrk(0);
  if (brk_now == reinterpret_cast<void*>(-1)) {
    std::free(big);
    return false;
  }
  const auto* brk_after = static_cast<const char*>(brk_now);
  // From the brk heap (below its end), not a mapping of its own (brk refused,
  // or a reserve above the mmap threshold): mappings lie far above it.
  const bool from_brk = big < brk_after && reserve <= static_cast<std::size_t>(brk_after - big);
  const auto big_at = reinterpret_cast<std::uintptr_t>(big);
  std::free(big);
  if (!from_brk) return false;
  // Fill the top up to the next 2 MB boundary with a block that stays
  // allocated (its pages are never touched: no memory is used), so that the
  // next allocation's chunk starts just below the boundary. A free chunk of
  // the filler's size elsewhere in the heap would serve the request instead
  // of the top: such blocks are held (so that the next try cannot get them)
  // and freed at the end, up to 64 tries.
  const std::uintptr_t top = big_at - kChunkHeader;
  const std::uintptr_t aligned = (top + 4 * kChunkHeader + kHuge - 1) & ~(kHuge - 1);
  void* held[64];
  int n_held = 0;
  bool placed = false;
  while (n_held < 64) {
    void* filler = std::malloc(aligned - top - 3 * kChunkHeader);
    if (!filler) break;
    if (reinterpret_cast<std::uintptr_t>(filler) == big_at) {
      placed = true;
      break;
    }
    held[n_held++] = filler;
  }
  for (int i = 0; i < n_held; ++i) std::free(held[i]);
  if (!placed) return false;
  // The reserve past the boundary, less its last 2 MB (the top chunk's
  // header there has been written).
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(brk_after)) & ~(kHuge - 1);
  if (end < aligned + 2 * kHuge) return false;
  return ::madvise(reinterpret_cast<void*>(aligned), end - kHuge - aligned, MADV_HUGEPAGE) == 0;
#else
  (void)reserve;
  return false;
#endif
}

}  // namespace teamgrasp::formats
