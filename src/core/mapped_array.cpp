#include "rescuemap/core/mapped_array.hpp"

#include <sys/mman.h>

#include <cstdint>

namespace rescuemap {

namespace detail {
namespace {
constexpr std::size_t kSmallPage = 4096;
constexpr std::size_t kHugePage = std::size_t{2} << 20;

void* map_aligned(std::size_t bytes, std::size_t align) {
  // Over-map by one alignment unit and cut the ends off, so that a mapping of
  // 2 MiB pages starts on a 2 MiB boundary (otherwise the kernel cannot back
  // its first and last pages with huge pages, and mremap splits them).
  const std::size_t extra = align > kSmallPage ? align : 0;
  void* raw = ::mmap(nullptr, bytes + extra, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  auto* base = static_cast<char*>(raw);
  if (extra == 0) return base;
  const auto addr = reinterpret_cast<std::uintptr_t>(base);
  const std::size_t lead = (align - addr % align) % align;
  if (lead > 0) ::munmap(base, lead);
  if (extra - lead > 0) ::munmap(base + lead + bytes, extra - lead);
  // 2 MiB pages: 512x fewer page faults and TLB misses on the random probes.
  ::madvise(base + lead, bytes, MADV_HUGEPAGE);
  return base + lead;
}
}  // namespace

std::size_t round_to_pages(std::size_t bytes) {
  const std::size_t page = bytes >= kHugePage ? kHugePage : kSmallPage;
  return (bytes + page - 1) / page * page;
}

void* map_pages(std::size_t bytes) { return map_aligned(bytes, bytes >= kHugePage ? kHugePage : kSmallPage); }

void* remap_pages(void* p, std::size_t old_bytes, std::size_t new_bytes) {
  // In place if the address range after the mapping is free; otherwise the old
  // pages are moved (page-table entries only) to the front of a new aligned
  // mapping. Either way no byte is copied and no old page is faulted again.
  void* q = ::mremap(p, old_bytes, new_bytes, 0);
  if (q != MAP_FAILED) {
    if (new_bytes >= kHugePage) ::madvise(q, new_bytes, MADV_HUGEPAGE);
    return q;
  }
  void* fresh = map_pages(new_bytes);
  q = ::mremap(p, old_bytes, old_bytes, MREMAP_MAYMOVE | MREMAP_FIXED, fresh);
  if (q == MAP_FAILED) {
    unmap_pages(fresh, new_bytes);
    throw std::bad_alloc();
  }
  return q;
}

void unmap_pages(void* p, std::size_t bytes) noexcept { ::munmap(p, bytes); }
}  // namespace detail

}  // namespace rescuemap
