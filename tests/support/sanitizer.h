// Whether this test binary is built with AddressSanitizer: GCC defines __SANITIZE_ADDRESS__,
// clang says so through __has_feature(address_sanitizer) only. One place for the tests that
// must skip themselves under ASan (address-space limits leave its allocator no room).
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define DQPOSE_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DQPOSE_TEST_ASAN 1
#endif
#endif
#ifndef DQPOSE_TEST_ASAN
#define DQPOSE_TEST_ASAN 0
#endif
