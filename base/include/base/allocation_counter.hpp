#pragma once
// Counts heap allocations made by the calling thread while a scope is armed. The hooks replace
// the global operator new family and, outside sanitizer builds, malloc/calloc/realloc, so
// allocations inside C libraries (libpng, zlib) are seen too. The hooks are the library
// sf_allocation_counter, apart from sf_base, so that only the binaries that link it carry them.
#include <cstdint>

namespace sf {

class AllocationScope {
 public:
  AllocationScope();   // arms counting on this thread
  ~AllocationScope();  // disarms
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  // Allocations on this thread since this scope was armed.
  std::uint64_t count() const;

 private:
  std::uint64_t start_;
};

// True where malloc itself is hooked (not under ASan, which owns malloc).
bool allocation_counter_sees_malloc();

}  // namespace sf
