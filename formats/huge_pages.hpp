#pragma once
/// \file The process heap on 2 MB pages, for short-lived processes that
/// allocate a few megabytes and exit (the online `teamgrasp plan`).
///
/// On a virtual machine every first touch of a 4 kB page is a page fault that
/// leaves the guest; on the project's 2-core VM one costs about 11 us, a
/// fault on a 2 MB transparent huge page about 150 us (bench/README.md,
/// "online"). A plan from the chair's cache touched about 210 fresh 4 kB heap
/// pages (2-3 ms of a 20 ms run); on huge pages it touches one.
#include <cstddef>

namespace teamgrasp::formats {

/// Asks for the next `reserve` bytes of the heap to be backed by transparent
/// huge pages (madvise MADV_HUGEPAGE), before anything touches them:
/// glibc's main arena is grown by `reserve` and aligned to 2 MB (the gap to
/// the boundary stays allocated and untouched), freed memory is not handed
/// back to the system, allocations up to 32 MB come from the heap instead of
/// mappings of their own, and every thread allocates from the main arena
/// (M_ARENA_MAX 1, so that a second thread's allocations land there too).
/// For the start of main() of a process that lives for milliseconds to
/// seconds; its effect on a long-lived one is memory kept, never a fault.
/// `reserve`: 4 to 24 MB (the blocks glibc takes from the heap). Returns
/// false where the C library is not glibc, the heap is not grown by brk, the
/// boundary cannot be reached or the kernel refuses; the malloc settings then
/// stay changed, and the heap may stay grown by the reserve (untouched, so no
/// memory is used). Transparent huge pages off makes the madvise a no-op (no
/// error): the heap stays on 4 kB pages.
bool heap_on_huge_pages(std::size_t reserve = std::size_t{16} << 20);

}  // namespace teamgrasp::formats
