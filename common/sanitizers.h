#pragma once
// RLC_UNDER_ADDRESS_SANITIZER is 1 in a build with AddressSanitizer, which replaces the allocator
// and needs more address space: gcc says __SANITIZE_ADDRESS__, clang 14 only answers __has_feature.

#if defined(__SANITIZE_ADDRESS__)
#define RLC_UNDER_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RLC_UNDER_ADDRESS_SANITIZER 1
#endif
#endif
#ifndef RLC_UNDER_ADDRESS_SANITIZER
#define RLC_UNDER_ADDRESS_SANITIZER 0
#endif
