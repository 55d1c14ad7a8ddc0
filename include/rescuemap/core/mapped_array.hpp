#pragma once
// A growable array of trivially relocatable elements in its own anonymous memory
// mapping (Linux mmap/mremap). For the structures that must take a large batch
// without a pause: growing never copies the elements (the page tables move),
// and fresh storage reads as zero bytes without being touched. Used by the
// sparse point map and the incremental search index.

#include <cstddef>
#include <cstring>
#include <new>
#include <type_traits>

namespace rescuemap {

namespace detail {
// Anonymous private mappings (Linux): zero-filled, 2 MiB pages advised. Throw std::bad_alloc.
void* map_pages(std::size_t bytes);
void* remap_pages(void* p, std::size_t old_bytes, std::size_t new_bytes);
void unmap_pages(void* p, std::size_t bytes) noexcept;
std::size_t round_to_pages(std::size_t bytes);
}  // namespace detail

// A growable array in its own memory mapping. Growth is mremap (no element is
// copied); new storage reads as zero bytes, so for trivial T (the hash tables)
// assign_zeroed() is free until a page is written. T must be trivially
// destructible and relocatable by moving its bytes (true for Eigen's fixed-size
// float vectors, which are a plain float[3]).
template <typename T>
class MappedArray {
  static_assert(std::is_trivially_destructible_v<T>);

 public:
  using value_type = T;
  MappedArray() = default;
  MappedArray(const MappedArray& o) { copy_from(o); }
  MappedArray& operator=(const MappedArray& o) {
    if (this != &o) {
      release();
      copy_from(o);
    }
    return *this;
  }
  MappedArray(MappedArray&& o) noexcept : data_(o.data_), size_(o.size_), cap_(o.cap_), bytes_(o.bytes_) {
    o.data_ = nullptr;
    o.size_ = o.cap_ = o.bytes_ = 0;
  }
  MappedArray& operator=(MappedArray&& o) noexcept {
    if (this != &o) {
      release();
      data_ = o.data_;
      size_ = o.size_;
      cap_ = o.cap_;
      bytes_ = o.bytes_;
      o.data_ = nullptr;
      o.size_ = o.cap_ = o.bytes_ = 0;
    }
    return *this;
  }
  ~MappedArray() { release(); }

  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }

  void reserve(std::size_t n) {
    if (n <= cap_) return;
    const std::size_t bytes = detail::round_to_pages(n * sizeof(T));
    data_ = static_cast<T*>(data_ ? detail::remap_pages(data_, bytes_, bytes) : detail::map_pages(bytes));
    bytes_ = bytes;
    cap_ = bytes / sizeof(T);
  }
  void push_back(const T& v) {
    if (size_ == cap_) reserve(cap_ < 1024 ? 1024 : cap_ * 2);
    ::new (static_cast<void*>(data_ + size_)) T(v);
    ++size_;
  }
  // Appends n elements; the mapping grows at least geometrically, so a run of
  // appends costs amortised O(1) page-table work per element and copies nothing.
  void append(const T* first, std::size_t n) {
    if (size_ + n > cap_) reserve(size_ + n > 2 * cap_ ? size_ + n : 2 * cap_);
    for (std::size_t i = 0; i < n; ++i) ::new (static_cast<void*>(data_ + size_ + i)) T(first[i]);
    size_ += n;
  }
  // n copies of v, replacing the contents (in the pages already mapped where they suffice).
  void assign(std::size_t n, const T& v) {
    size_ = 0;
    reserve(n);
    for (std::size_t i = 0; i < n; ++i) ::new (static_cast<void*>(data_ + i)) T(v);
    size_ = n;
  }
  // n elements of zero bytes (trivial T only), in fresh pages.
  void assign_zeroed(std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    release();
    reserve(n);
    size_ = n;
  }
  // The first n elements set to zero bytes in the pages already mapped (trivial T only).
  void reset_zeroed(std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    reserve(n);
    if (n > 0) std::memset(static_cast<void*>(data_), 0, n * sizeof(T));
    size_ = n;
  }
  void clear() { size_ = 0; }
  void release() noexcept {
    if (data_) detail::unmap_pages(data_, bytes_);
    data_ = nullptr;
    size_ = cap_ = bytes_ = 0;
  }

 private:
  void copy_from(const MappedArray& o) {
    reserve(o.size_);
    for (std::size_t i = 0; i < o.size_; ++i) ::new (static_cast<void*>(data_ + i)) T(o.data_[i]);
    size_ = o.size_;
  }
  T* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t cap_ = 0;    // elements that fit in the mapping
  std::size_t bytes_ = 0;  // length of the mapping
};

}  // namespace rescuemap
