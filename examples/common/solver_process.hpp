#pragma once
// Process settings of the pose-graph tools (subslam_optimize, and subslam_solver_bench so that
// its in-process seconds are the tool's): the heap, CHOLMOD's OpenMP threads and the BLAS.

#include <subslam/solver/blas_threads.hpp>
#if defined(__GLIBC__)  // defined by the header above
#include <dlfcn.h>
#include <malloc.h>
#endif

namespace subslam::examples {

inline void configure_solver_process() {
#if defined(__GLIBC__)
  // A one-shot tool: keep freed memory in the heap rather than returning it to the kernel.
  // CHOLMOD allocates and frees its work arrays per factorization; with glibc's defaults the
  // ones above 128 KB are fresh mmaps, and every page of them faults again (10% of the process
  // on smallGrid3D, where page faults are a large share of a 30 ms run).
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
  // CHOLMOD built with OpenMP (Debian's) runs loops of its supernodal factorization on a
  // compile-time 4 threads, whatever OMP_NUM_THREADS says; on a machine with fewer idle cores
  // the extra threads mostly spin (a fifth of the CPU time of sphere2500 random100 here).
  // Dynamic adjustment lets the OpenMP runtime use only the cores the load leaves free. Looked
  // up at run time: the tool does not link OpenMP itself, CHOLMOD may or may not bring it.
  using SetDynamic = void (*)(int);
  if (const auto set_dynamic = reinterpret_cast<SetDynamic>(dlsym(RTLD_DEFAULT, "omp_set_dynamic")))
    set_dynamic(1);
#endif
  use_single_threaded_blas_unless_set();
}

}  // namespace subslam::examples
