#include "model/torch_backend.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include <stdexcept>
#include <string>

namespace occloop::model {

namespace {
// Looked up at run time: libtorch links the BLAS that Debian's alternatives
// select (libblas.so.3), OpenBLAS or another; only OpenBLAS has these.
using SetThreadsFn = void (*)(int);
using GetThreadsFn = int (*)();
SetThreadsFn OpenBlasSet() {
  static const auto fn = reinterpret_cast<SetThreadsFn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  return fn;
}
GetThreadsFn OpenBlasGet() {
  static const auto fn = reinterpret_cast<GetThreadsFn>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return fn;
}
}  // namespace

void impl::SetIntraOpThreads(int threads) {
  if (threads < 1) throw std::invalid_argument("SetIntraOpThreads: threads must be >= 1, got " + std::to_string(threads));
  if (torch::get_num_threads() != threads) torch::set_num_threads(threads);
  if (SetThreadsFn set = OpenBlasSet(); set != nullptr && impl::BlasThreads() != threads) set(threads);
}

int impl::BlasThreads() {
  GetThreadsFn get = OpenBlasGet();
  return get != nullptr ? get() : -1;
}

}  // namespace occloop::model
