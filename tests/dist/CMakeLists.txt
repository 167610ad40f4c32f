# test_dist has its own main (the MPI session). One process: label dist; under mpirun -np 2 and
# -np 3 (as root and on fewer cores than ranks, as CI runs): label mpi.
slf_add_test(dist SOURCES test_dist.cpp DEPS slf::dist slf::compress)
if(SLF_MPI AND SLF_MPIEXEC)
  foreach(np 2 3)
    add_test(NAME dist.mpi_np${np}
      COMMAND ${SLF_MPIEXEC} --oversubscribe --allow-run-as-root -np ${np} $<TARGET_FILE:test_dist>)
    set_tests_properties(dist.mpi_np${np} PROPERTIES LABELS "mpi;dist" TIMEOUT 120)
  endforeach()
endif()

# The slf command under mpirun against one process (tests/dist/mpi_cli.sh).
if(SLF_MPI AND SLF_MPIEXEC)
  foreach(case bake bake-kill compress compress-kill compress-subsample generate precompute)
    foreach(np 2 3)
      add_test(NAME dist.mpi_cli_${case}_np${np}
        COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_cli.sh ${SLF_MPIEXEC} $<TARGET_FILE:slf> ${np} ${case})
      set_tests_properties(dist.mpi_cli_${case}_np${np} PROPERTIES LABELS "mpi;dist" TIMEOUT 180)
    endforeach()
  endforeach()
endif()
