#include "base/allocation_counter.hpp"

#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
// Plain thread-locals with constant initialisation: reading them never allocates.
thread_local int g_armed = 0;
thread_local std::uint64_t g_count = 0;

inline void note_allocation() {
  if (g_armed > 0) ++g_count;
}

}  // namespace

// GCC says __SANITIZE_ADDRESS__; clang says __has_feature(address_sanitizer).
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SF_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(SF_ASAN)
#define SF_HOOK_MALLOC 0
#else
#define SF_HOOK_MALLOC 1
#endif

#if SF_HOOK_MALLOC
// glibc's own entry points, so the hooks can forward to the real allocator.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);

void* malloc(std::size_t size) {
  note_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  note_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  note_allocation();
  return __libc_realloc(p, size);
}
}
#endif

// operator new goes through malloc when malloc is hooked, so count it once only.
#if SF_HOOK_MALLOC
#define SF_NOTE_NEW()
#else
#define SF_NOTE_NEW() note_allocation()
#endif

void* operator new(std::size_t size) {
  SF_NOTE_NEW();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  SF_NOTE_NEW();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void* operator new(std::size_t size, std::align_val_t alignment) {
  note_allocation();  // posix_memalign is not hooked
  void* p = nullptr;
  if (posix_memalign(&p, static_cast<std::size_t>(alignment), size == 0 ? 1 : size) == 0) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t alignment) { return operator new(size, alignment); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace sf {

AllocationScope::AllocationScope() : start_(g_count) { ++g_armed; }
AllocationScope::~AllocationScope() { --g_armed; }
std::uint64_t AllocationScope::count() const { return g_count - start_; }
bool allocation_counter_sees_malloc() { return SF_HOOK_MALLOC != 0; }

}  // namespace sf
