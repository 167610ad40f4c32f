cmake_minimum_required(VERSION 3.25)
project(slfkit VERSION 0.1.0 LANGUAGES CXX)

# ccache when present (the install script adds it): rebuilds after a branch switch take seconds.
find_program(SLF_CCACHE ccache)
if(SLF_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SLF_CCACHE})
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# Position-independent module libraries: the OpenSceneGraph kit (a shared library, src/osg) links
# them. -fno-semantic-interposition keeps calls within a library as direct (and inlinable) as in
# an executable: nothing interposes the modules' functions.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SLF_WERROR "Treat warnings as errors (CI)" OFF)
option(SLF_BUILD_TESTS "Build the test suite" ON)
option(SLF_BUILD_BENCH "Build the benchmarks" ON)
option(SLF_SANITIZE "Instrument everything with AddressSanitizer + UndefinedBehaviorSanitizer at -O1 (make test SANITIZE=1)" OFF)
option(SLF_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; instruments every module)" OFF)

if(SLF_SANITIZE OR SLF_FUZZ)
  # -O1 comes after the build type's -O3 on the command line, so it wins: sanitized builds stay
  # fast enough to run the whole suite. Every finding is fatal (no recovery), with a stack.
  add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SLF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SLF_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenEXR 3.1 REQUIRED CONFIG)
find_package(Imath REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(CLI11 2.1 REQUIRED CONFIG)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
# zstd frames around files on disk (slf/core/zstd_frame.h).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# MPI (OpenMPI): mpirun -np N slf bake|compress|generate (src/dist). On when found; OFF builds
# the same code as one process.
find_package(MPI COMPONENTS CXX QUIET)
option(SLF_MPI "Distributed bake, generation and compression over MPI (src/dist)" ${MPI_CXX_FOUND})
if(SLF_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "SLF_MPI is ON but no MPI was found (bash scripts/install-deps.sh installs OpenMPI)")
endif()
find_program(SLF_MPIEXEC NAMES mpirun mpiexec)

# Common compile settings for every slfkit target.
add_library(slf_options INTERFACE)
target_compile_options(slf_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -fno-semantic-interposition)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wrestrict positives inside std::string concatenation (GCC bug 105329).
  target_compile_options(slf_options INTERFACE -Wno-restrict)
endif()
if(SLF_WERROR)
  target_compile_options(slf_options INTERFACE -Werror)
endif()
target_include_directories(slf_options INTERFACE ${PROJECT_SOURCE_DIR}/include)

# slf_add_module(name SOURCES ... DEPS ...): one library target per module.
function(slf_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(slf_${name} STATIC ${M_SOURCES})
  target_link_libraries(slf_${name} PUBLIC slf_options ${M_DEPS})
  add_library(slf::${name} ALIAS slf_${name})
endfunction()

# Modules in dependency order (docs/architecture.md); each src/<module> defines slf_<module>.
set(SLF_MODULES core directions slf dist compress scene denoise package_format atlas bake material generate package render fidelity osg)
set(SLF_BUILT_MODULES "")
foreach(module IN LISTS SLF_MODULES)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
    list(APPEND SLF_BUILT_MODULES ${module})
  endif()
endforeach()
add_subdirectory(apps/slf)
add_subdirectory(apps/viewer)

if(SLF_FUZZ)
  add_subdirectory(fuzz)
endif()
if(SLF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(SLF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
