#include <doctest/doctest.h>

#include <dlfcn.h>

#include <cstdlib>
#include <string>
#include <subslam/solver/blas_threads.hpp>

namespace {

// The BLAS's own view of its thread count, when it reports one (OpenBLAS does; ATLAS does not).
int blas_thread_count() {
  using GetThreads = int (*)();
  const auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return get ? get() : -1;
}

}  // namespace

TEST_CASE("set_blas_threads sets the count of the BLAS this test runs on, when it has a setter") {
  const bool has_setter = dlsym(RTLD_DEFAULT, "openblas_set_num_threads") != nullptr;
  if (!has_setter) {
    CHECK_FALSE(subslam::set_blas_threads(1));
    MESSAGE("the loaded BLAS has no thread setter (ATLAS or the reference BLAS): nothing to set");
    return;
  }
  REQUIRE(subslam::set_blas_threads(2));
  CHECK(blas_thread_count() == 2);
  REQUIRE(subslam::set_blas_threads(1));
  CHECK(blas_thread_count() == 1);
  REQUIRE(subslam::set_blas_threads(0));  // below one means one
  CHECK(blas_thread_count() == 1);
}

TEST_CASE("use_single_threaded_blas_unless_set keeps a count chosen in OPENBLAS_NUM_THREADS") {
  const bool has_setter = dlsym(RTLD_DEFAULT, "openblas_set_num_threads") != nullptr;
  const char* before = std::getenv("OPENBLAS_NUM_THREADS");
  const std::string saved = before ? before : "";
  subslam::set_blas_threads(2);
  setenv("OPENBLAS_NUM_THREADS", "2", 1);
  CHECK_FALSE(subslam::use_single_threaded_blas_unless_set());
  if (has_setter) CHECK(blas_thread_count() == 2);
  unsetenv("OPENBLAS_NUM_THREADS");
  CHECK(subslam::use_single_threaded_blas_unless_set() == has_setter);
  if (has_setter) CHECK(blas_thread_count() == 1);
  if (before) setenv("OPENBLAS_NUM_THREADS", saved.c_str(), 1);
}
