# MPI benchmark: strong scaling (2 ranks x 1 thread vs 1 process x 2 threads) of the
# bake and of the paper-scale compression, weak scaling of the bake to 3 ranks, bytes exchanged
# per compression iteration (counted by the dist layer) and a model of larger clusters
# (dist_model.h). It launches `mpirun ... slf` itself; without MPI it records why it skipped.
slf_add_bench(dist SOURCES dist.cpp DEPS slf::core)
add_dependencies(bench_dist slf)
if(SLF_MPI AND SLF_MPIEXEC)
  set(_slf_bench_mpiexec "${SLF_MPIEXEC}")
else()
  set(_slf_bench_mpiexec "")
endif()
target_compile_definitions(bench_dist PRIVATE SLF_BENCH_SLF="$<TARGET_FILE:slf>" SLF_BENCH_MPIEXEC="${_slf_bench_mpiexec}")
