// Intra-op threads of the model's compute: libtorch's and the BLAS's.
//
// Debian's libtorch calls the system BLAS (OpenBLAS with libopenblas0-pthread)
// for its matrix products, and torch::set_num_threads does not reach it: the
// pthread build keeps nproc - 1 workers of its own that spin between products.
// On a 2-core machine with a second process busy (the other -j worker, a
// training run) they preempt the caller half a million times in a 9 s episode
// and double the model's time per decision (model/README.md "Threads").
// SetIntraOpThreads sets both; it is a plain-C++ header (no torch include).
#pragma once

namespace occloop::model {

/// torch::set_num_threads(threads) and, when the loaded BLAS is OpenBLAS,
/// openblas_set_num_threads(threads). @throws std::invalid_argument when threads < 1.
void SetIntraOpThreads(int threads);

/// The BLAS's thread count: openblas_get_num_threads(), or -1 when the loaded
/// BLAS is not OpenBLAS.
int BlasThreads();

}  // namespace occloop::model
