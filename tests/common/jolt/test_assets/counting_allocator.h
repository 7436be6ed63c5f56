// A counting global allocator, the oracle of the headers' allocation guarantees ("no heap after
// construction"). While g_count_allocations is set, every heap allocation of the process bumps
// g_allocations and raises g_largest_allocation to its size if larger:
//   - operator new / new[] (replaced here; they forward to malloc, so each counts once);
//   - the malloc family: malloc, calloc, realloc (size > 0), reallocarray, posix_memalign,
//     aligned_alloc, memalign, valloc, pvalloc. Eigen allocates dynamic matrices and temporaries
//     through Eigen::internal::aligned_malloc -> std::malloc, never through operator new, so a
//     counter of operator new alone is blind to them (the defect this header fixes,
//     CountingAllocator.SeesEigenMallocAllocations_RegressionBlindToMalloc).
// free/operator delete are not counted: a hot loop that frees without allocating does not exist
// in the code under test, and a reallocation always shows up as an allocation.
//
// How the malloc family is counted depends on the build:
//   - glibc, no sanitizer: the functions are defined here and, being defined in the executable,
//     interpose glibc's by ELF symbol interposition for the whole process, shared libraries
//     included (glibc manual, "Replacing malloc"). They forward to glibc's own allocator through
//     its exported entry points __libc_malloc / __libc_calloc / __libc_realloc / __libc_free /
//     __libc_memalign / __libc_valloc / __libc_pvalloc, so every pointer still belongs to glibc's
//     heap (free, malloc_usable_size and realloc of pointers allocated anywhere stay correct).
//     dlsym(RTLD_NEXT, "malloc") is not used: dlsym itself calls calloc, which needs a
//     bootstrap allocator and pointers that must then never reach glibc's free.
//   - AddressSanitizer / ThreadSanitizer / MemorySanitizer: the sanitizer runtime already
//     interposes malloc and operator new; a second interposition would hand its pointers to
//     glibc and the reverse. There the counting is a sanitizer malloc hook
//     (__sanitizer_install_malloc_and_free_hooks, sanitizer/allocator_interface.h), called on
//     every allocation of the sanitizer's allocator: malloc family and operator new alike, so
//     the sanitizer build checks the same guarantee (not only Eigen's). Eigen's own
//     EIGEN_RUNTIME_NO_MALLOC was not chosen: its check is an eigen_assert compiled out by
//     NDEBUG (the sanitizer step builds Release) and it must be defined in every library
//     translation unit, and it sees only Eigen.
// The counters count every thread of the process (the code under test is single-threaded;
// a test keeps the window free of other threads' work).
//
// It REPLACES global allocation functions, so include it in exactly one source file of a test
// binary (a second definition fails to link).
#pragma once

#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define JOLT_COUNTING_ALLOCATOR_SANITIZER_HOOK 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define JOLT_COUNTING_ALLOCATOR_SANITIZER_HOOK 1
#endif
#if !defined(JOLT_COUNTING_ALLOCATOR_SANITIZER_HOOK) && !defined(__GLIBC__)
#error "counting_allocator.h interposes glibc's malloc (__libc_malloc...); port it to this libc"
#endif

namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};
std::atomic<std::size_t> g_largest_allocation{0};

// How this build counts (printed by the counter's own tests).
#if defined(JOLT_COUNTING_ALLOCATOR_SANITIZER_HOOK)
[[maybe_unused]] constexpr const char* kCountingScheme = "sanitizer malloc hook";
#else
[[maybe_unused]] constexpr const char* kCountingScheme = "glibc malloc interposition";
#endif

// Called on every allocation; must not allocate.
inline void noteAllocation(std::size_t size) {
  if (!g_count_allocations.load(std::memory_order_relaxed)) return;
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  std::size_t seen = g_largest_allocation.load(std::memory_order_relaxed);
  while (size > seen && !g_largest_allocation.compare_exchange_weak(seen, size)) {
  }
}
}  // namespace

#if defined(JOLT_COUNTING_ALLOCATOR_SANITIZER_HOOK)

extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void countingMallocHook(const volatile void*, std::size_t size) { noteAllocation(size); }
void countingFreeHook(const volatile void*) {}
// Installed during static initialisation, before main and any test thread.
[[maybe_unused]] const int g_installed_hooks =
    __sanitizer_install_malloc_and_free_hooks(countingMallocHook, countingFreeHook);
}  // namespace

#else  // glibc interposition

extern "C" {
// glibc's own allocator, exported for exactly this purpose (forwarding from a replacement).
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void __libc_free(void* pointer);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);

void* malloc(std::size_t size) noexcept {
  noteAllocation(size);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  std::size_t bytes = 0;
  noteAllocation(__builtin_mul_overflow(count, size, &bytes) ? SIZE_MAX : bytes);
  return __libc_calloc(count, size);
}
// realloc(p, 0) frees; any other size may move the block, so it counts as an allocation.
void* realloc(void* pointer, std::size_t size) noexcept {
  if (size > 0) noteAllocation(size);
  return __libc_realloc(pointer, size);
}
void* reallocarray(void* pointer, std::size_t count, std::size_t size) noexcept {
  std::size_t bytes = 0;
  if (__builtin_mul_overflow(count, size, &bytes)) {
    errno = ENOMEM;
    return nullptr;
  }
  return realloc(pointer, bytes);
}
void free(void* pointer) noexcept { __libc_free(pointer); }
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  noteAllocation(size);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  return memalign(alignment, size);
}
// POSIX: the alignment must be a power of two multiple of sizeof(void*), else EINVAL.
int posix_memalign(void** result, std::size_t alignment, std::size_t size) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0 || alignment == 0) {
    return EINVAL;
  }
  void* pointer = memalign(alignment, size);
  if (pointer == nullptr) return ENOMEM;
  *result = pointer;
  return 0;
}
void* valloc(std::size_t size) noexcept {
  noteAllocation(size);
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) noexcept {
  noteAllocation(size);
  return __libc_pvalloc(size);
}
}  // extern "C"

#if defined(__GNUC__) && !defined(__clang__)
// GCC 12 reports malloc/free inside replacement operator new/delete as mismatched (false positive).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
// Counted once, in malloc. Replaced (not left to libstdc++'s, which also calls malloc) so the
// count does not depend on how the standard library implements operator new.
void* operator new(std::size_t size) {
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

#endif  // JOLT_COUNTING_ALLOCATOR_SANITIZER_HOOK
