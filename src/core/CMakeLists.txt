slf_add_module(core
  SOURCES error.cpp atomic_file.cpp files.cpp progress.cpp parallel.cpp image.cpp memory_limit.cpp fault_injection.cpp large_buffer.cpp zstd_frame.cpp
  DEPS Eigen3::Eigen fmt::fmt TBB::tbb Imath::Imath PkgConfig::STB PkgConfig::ZSTD)
