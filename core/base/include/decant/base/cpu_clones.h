// DECANT_AVX2_CLONES before a function's definition builds it twice, for AVX2 and for any x86-64,
// and lets the dynamic loader choose one at start-up by the machine (GCC's target_clones). For the
// few loops where it pays (the sensor noise, the renderer's sub-pixel shift): both builds do the
// same IEEE operations, with no fused multiply-add (AVX2 alone has none), so their results are
// the same bit for bit. Nothing elsewhere: under clang and under the sanitizers (whose
// interceptors are not set up when the loader resolves the choice) a function is built once.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define DECANT_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DECANT_AVX2_CLONES
#endif
