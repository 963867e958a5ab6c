// Asking the kernel for transparent huge pages (2 MiB) under a large buffer
// about to be written for the first time.
//
// Why: a page of fresh memory costs a fault when it is first touched; on a
// virtual machine each fault can cost microseconds (on the project's host
// 36 MB written once took 100-160 ms in 4 KiB pages and 12-30 ms in huge
// pages: bench/README.md, the motion API). Linux's default policy
// (transparent_hugepage=madvise) gives huge pages only where asked.
#ifndef KINESPHERE_UTIL_HUGE_PAGES_H_
#define KINESPHERE_UTIL_HUGE_PAGES_H_

#include <cstddef>

namespace kinesphere::internal {

// Advises huge pages for the 2 MiB-aligned part of [data, data + bytes),
// when it holds at least one (buffers under 4 MiB are left alone). Best
// effort: nothing happens where the system does not offer them (another
// OS, THP disabled). Thread-safe; the memory's contents are unchanged.
void AdviseHugePages(void* data, std::size_t bytes);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_HUGE_PAGES_H_
