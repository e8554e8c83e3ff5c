#pragma once

// Whether this build runs under AddressSanitizer. Its allocator replaces
// glibc's malloc (malloc_trim has nothing to give back) and it reserves
// terabytes of address space (no RLIMIT_AS can be set), so the few tests of
// those two mechanisms skip themselves there.

namespace drc {

#if defined(__SANITIZE_ADDRESS__)
/// True in a -fsanitize=address build (gcc's spelling).
inline constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
/// True in a -fsanitize=address build (clang's spelling).
inline constexpr bool kAddressSanitizer = true;
#else
/// False: a build without AddressSanitizer.
inline constexpr bool kAddressSanitizer = false;
#endif
#else
/// False: a build without AddressSanitizer.
inline constexpr bool kAddressSanitizer = false;
#endif

}  // namespace drc
