# dist: the process group behind one interface (slf/dist/dist.h), and the raw SLF read once for
# all processes (slf/dist/shared_read.h).
# With SLF_MPI the same source is compiled against MPI; without it, a single process.
slf_add_module(dist SOURCES dist.cpp shared_read.cpp DEPS slf::core slf::slf)
if(SLF_MPI)
  target_compile_definitions(slf_dist PRIVATE SLF_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  target_link_libraries(slf_dist PRIVATE MPI::MPI_CXX)
endif()
