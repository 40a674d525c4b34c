#pragma once
/// TOFARM_TARGET_CLONES before a function compiles it for several instruction sets (GCC
/// function multi-versioning: AVX-512, AVX2 + FMA, baseline x86-64), and the best one for
/// the running CPU is picked at load time, so a loop vectorises as wide as the machine
/// allows without -march=native. Elsewhere (other compilers or CPUs) it expands to nothing.

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define TOFARM_TARGET_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define TOFARM_TARGET_CLONES
#endif
