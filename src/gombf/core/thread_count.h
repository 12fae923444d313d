// "threads: 0 means all cores", resolved in one place for every options struct with a `threads` field.
#pragma once

namespace gombf {

// `requested` when positive; otherwise OpenMP's default team size (all cores unless OMP_NUM_THREADS or
// omp_set_num_threads says otherwise), at least 1.
int ResolveThreadCount(int requested);

}  // namespace gombf
