#pragma once
// The thread count of the BLAS under CHOLMOD. CHOLMOD's supernodal factorizations (pose graphs,
// bundle adjustment's reduced camera system) hand their dense blocks to whichever BLAS the
// process loads at run time; on Debian the alternatives system picks it, and OpenBLAS's threaded
// build (libopenblas0-pthread) then starts one thread per core. Our blocks are mid-sized and the
// System already runs its own threads, so those BLAS threads cost more than they save: on a
// 2-core machine OpenBLAS's default two threads made a pose-graph solve (sphere2500, 100 wrong
// loops) take 1.26x the wall and 2.2x the CPU time of one thread, and a synchronous tum_fr1_rpy
// run 1.36x the CPU (9 s spinning) for 0.92x the wall time (docs/benchmarks.md, "OpenBLAS's
// threaded build with one thread"). The setter is looked up at run time: the library links no
// BLAS itself, and ATLAS or the reference BLAS, both single-threaded, offer none.

#include <cstdlib>
#include <initializer_list>

#if defined(__unix__) || defined(__APPLE__)
#include <dlfcn.h>
#endif

namespace subslam {

namespace detail {

#if defined(__unix__) || defined(__APPLE__)
inline void* loaded_blas_symbol(const char* name) {
  if (void* symbol = dlsym(RTLD_DEFAULT, name)) return symbol;
  // A module loaded with RTLD_LOCAL (a Python extension) keeps CHOLMOD's BLAS out of the global
  // scope: ask the BLAS already loaded (RTLD_NOLOAD never loads one) and its dependencies.
  for (const char* library : {"libblas.so.3", "libopenblas.so.0"}) {
    if (void* handle = dlopen(library, RTLD_LAZY | RTLD_NOLOAD)) {
      void* symbol = dlsym(handle, name);
      dlclose(handle);
      if (symbol) return symbol;
    }
  }
  return nullptr;
}
#endif

}  // namespace detail

/// Sets the number of threads of the BLAS loaded in this process when it has a run-time setter
/// (OpenBLAS's `openblas_set_num_threads`); returns whether it had one. Call it before the first
/// solve, from one thread: it changes the BLAS for the whole process, numpy's included.
inline bool set_blas_threads(int threads) {
#if defined(__unix__) || defined(__APPLE__)
  using SetThreads = void (*)(int);
  if (const auto set = reinterpret_cast<SetThreads>(detail::loaded_blas_symbol("openblas_set_num_threads"))) {
    set(threads < 1 ? 1 : threads);
    return true;
  }
#else
  (void)threads;
#endif
  return false;
}

/// One BLAS thread unless the user chose a count in OPENBLAS_NUM_THREADS: what subslam's tools
/// do at start, and what a program running the System on a small machine would want too.
inline bool use_single_threaded_blas_unless_set() {
  const char* chosen = std::getenv("OPENBLAS_NUM_THREADS");
  if (chosen && *chosen) return false;
  return set_blas_threads(1);
}

}  // namespace subslam
