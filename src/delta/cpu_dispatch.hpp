#pragma once
// DELTA_CLONED before a hot function's definition: GCC compiles it twice, for x86-64 as such and
// for x86-64-v3 (AVX2, whose three-operand instructions need far fewer register copies), and the
// loader picks the clone the CPU can run. The library is compiled without FMA contraction
// (src/CMakeLists.txt), so both clones do the same IEEE operations in the same order and give the
// same bits: a run's results do not depend on the machine.
//
// A cloned function must not throw. GCC 12 takes a call to it from its own file as one that cannot
// throw, so an exception through it ends in std::terminate. The cloned cores report failures
// (kinematics.cpp: PoseStatus; PlantKernel: false) and plain wrappers throw.
//
// DELTA_NO_CPU_CLONES turns the clones off: ThreadSanitizer's build (preset tsan) needs it, since
// the loader runs a clone's resolver before the sanitizer's runtime is up.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(DELTA_NO_CPU_CLONES)
#define DELTA_CLONED __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define DELTA_CLONED
#endif
