cmake_minimum_required(VERSION 3.25)
project(SeedDEM VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SEEDDEM_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(SEEDDEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SEEDDEM_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (needs clang++ with -fsanitize=fuzzer)" OFF)
option(SEEDDEM_BUILD_BENCHMARKS "Build scaling/ (peer driver; micro-benchmarks if Google Benchmark is installed)" ON)

set(SEEDDEM_ARCH "auto" CACHE STRING
    "Target CPU for -march (e.g. native, x86-64-v3); auto: x86-64-v3 if the building CPU has it; empty: the compiler's generic default")
if(SEEDDEM_ARCH STREQUAL "auto")
  # The build machine is the machine that runs (a workstation, or a cluster
  # node building for its partition): use AVX2 when this CPU has it. A binary
  # for other CPUs: -DSEEDDEM_ARCH= (generic) or an explicit -march name.
  set(_v3_probe "${CMAKE_BINARY_DIR}/cpu_probe/has_x86_64_v3.cpp")
  file(WRITE "${_v3_probe}"
       "int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"x86-64-v3\") ? 0 : 1; }\n")
  try_run(_v3_run _v3_compiled "${CMAKE_BINARY_DIR}/cpu_probe" "${_v3_probe}")
  if(_v3_compiled AND _v3_run EQUAL 0)
    set(_seeddem_march "x86-64-v3")
  else()
    set(_seeddem_march "")
  endif()
  message(STATUS "SeedDEM: SEEDDEM_ARCH=auto -> '${_seeddem_march}'")
else()
  set(_seeddem_march "${SEEDDEM_ARCH}")
endif()

add_compile_options(-Wall -Wextra)
if(_seeddem_march)
  # Wider instructions only: -ffp-contract=off keeps the compiler from fusing
  # a*b+c into an FMA, so every floating-point result is bitwise that of the
  # generic build (checked with seeddem_peer_bench's state_hash). The binary
  # then runs only on CPUs with that instruction set (valgrind 3.19 cannot
  # run AVX-512 code: use x86-64-v3 for callgrind profiles).
  add_compile_options(-march=${_seeddem_march} -ffp-contract=off)
endif()
if(SEEDDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- dependencies: Debian 12 packages only (scripts/install-deps.sh) ----
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Boost.Math is header-only
find_package(PkgConfig REQUIRED)
# PETSc and the parallel HDF5 come through pkg-config. VTK and PETSc also pull
# in the serial HDF5: we link the MPI one explicitly and check H5_HAVE_PARALLEL.
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
pkg_check_modules(HDF5P REQUIRED IMPORTED_TARGET hdf5-openmpi)
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOGeometry IOXML
             FiltersSources)

# generated/seeddem/version.hpp: written now and refreshed before every
# build (cmake/write_version.cmake), so the git describe is the build's.
set(_version_args -DSRC=${CMAKE_SOURCE_DIR} -DIN=${CMAKE_SOURCE_DIR}/cmake/version.hpp.in
    -DOUT=${CMAKE_BINARY_DIR}/generated/seeddem/version.hpp -DPROJECT_VERSION=${PROJECT_VERSION})
execute_process(COMMAND ${CMAKE_COMMAND} ${_version_args} -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake)
add_custom_target(seeddem_version
                  COMMAND ${CMAKE_COMMAND} ${_version_args} -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake
                  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/seeddem/version.hpp
                  COMMENT "git describe -> version.hpp")

add_subdirectory(src)
if(SEEDDEM_BUILD_BENCHMARKS)
  add_subdirectory(scaling)
endif()

# The fuzzers are a separate project built with clang (tests/fuzz/CMakeLists.txt):
# the harnesses and everything they reach are compiled with
# -fsanitize=fuzzer-no-link,address,undefined. ctest builds it anyway (the
# fixture fuzz_build of the short fuzz runs, tests/CMakeLists.txt); this
# option builds it with the main build instead, into the same folder.
if(SEEDDEM_BUILD_FUZZERS)
  find_program(SEEDDEM_CLANGXX NAMES clang++ clang++-14)
  find_program(SEEDDEM_CLANG NAMES clang clang-14)
  if(SEEDDEM_CLANGXX AND SEEDDEM_CLANG)
    include(ExternalProject)
    ExternalProject_Add(seeddem_fuzzers
      SOURCE_DIR ${CMAKE_SOURCE_DIR}/tests/fuzz
      BINARY_DIR ${CMAKE_BINARY_DIR}/fuzz
      CMAKE_ARGS -DCMAKE_CXX_COMPILER=${SEEDDEM_CLANGXX} -DCMAKE_C_COMPILER=${SEEDDEM_CLANG}
                 -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
      INSTALL_COMMAND "" BUILD_ALWAYS ON)
  else()
    message(WARNING "SEEDDEM_BUILD_FUZZERS: clang/clang++ not found (Debian: clang libclang-rt-14-dev); no fuzzers")
  endif()
endif()

if(SEEDDEM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
