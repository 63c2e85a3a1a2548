// What keyfit asks of a compiler or CPU beyond standard C++, each behind a macro with a plain
// fallback, chosen at build time (and, for the x86-64 clones, at run time):
//   KEYFIT_RESTRICT        __restrict where GCC or Clang, else nothing
//   KEYFIT_UNLIKELY(x)     __builtin_expect(x, 0) where GCC or Clang, else x
//   KEYFIT_CLONES_AVX2     with GCC on x86-64 (glibc's ifunc): the function built for AVX2 beside
//                          the baseline, the CPU choosing at run time; else the baseline alone
//   KEYFIT_CLONES_V3       the same for x86-64-v3 (AVX2 with FMA)
//   KEYFIT_VECTOR_PAIR     1 where GCC's and Clang's vector extensions give two doubles in one
//                          register (SSE2, NEON), else 0 (a struct of two doubles: the same
//                          arithmetic, so the same results)
// -DKEYFIT_PORTABLE (cmake -DKEYFIT_PORTABLE=ON) takes every fallback: plain C++17 only.
// docs/runtime.md says which path gives which speed.
#pragma once

#if (defined(__GNUC__) || defined(__clang__)) && !defined(KEYFIT_PORTABLE)
#define KEYFIT_RESTRICT __restrict
#define KEYFIT_UNLIKELY(x) __builtin_expect(!!(x), 0)
#define KEYFIT_VECTOR_PAIR 1
#else
#define KEYFIT_RESTRICT
#define KEYFIT_UNLIKELY(x) (x)
#define KEYFIT_VECTOR_PAIR 0
#endif

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(KEYFIT_PORTABLE)
#define KEYFIT_CLONES_AVX2 __attribute__((target_clones("avx2", "default")))
#define KEYFIT_CLONES_V3 __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define KEYFIT_CLONES_AVX2
#define KEYFIT_CLONES_V3
#endif
