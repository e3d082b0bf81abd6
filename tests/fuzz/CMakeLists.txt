# libFuzzer harnesses (issue 10): the scene YAML parser and validator
# (InputNode + build_scene, up to the point before a run), the STL reader,
# the design-of-experiments CSV table reader and (issue 23) the checkpoint
# validator.
# A separate project because it must be built with clang and
# -fsanitize=fuzzer,address,undefined. The main build builds it from the
# ctest fixture fuzz_build (tests/CMakeLists.txt, when clang++ is found) for
# the short CI runs fuzz_short_scene / fuzz_short_stl, and as an
# ExternalProject with -DSEEDDEM_BUILD_FUZZERS=ON; or build it directly:
#
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang
#   cmake --build build-fuzz -j1
#   bash tests/fuzz/run_fuzz.sh build-fuzz 600     # 10 minutes each, nice -n 10
#
# Every input that ever crashed a harness is kept in regressions/ and
# replayed by the ctest test fuzz_regressions (added by the main build).
cmake_minimum_required(VERSION 3.25)
project(SeedDEMFuzz LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# -O1 -gline-tables-only by default (libFuzzer's documentation builds with
# -g -O1): per translation unit that is ~20 % less CPU than
# RelWithDebInfo's -O2 -g and as cheap as -O1 alone, and reports still name
# file:line (figures in README.md).
set(SEEDDEM_FUZZ_FLAGS "-O1 -gline-tables-only" CACHE STRING "optimisation / debug flags of the fuzz build")
separate_arguments(_fuzz_flags UNIX_COMMAND "${SEEDDEM_FUZZ_FLAGS}")
get_filename_component(SEEDDEM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
check_cxx_source_compiles("
#include <cstdint>
#include <cstddef>
extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }" SEEDDEM_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
if(NOT SEEDDEM_HAVE_LIBFUZZER)
  message(FATAL_ERROR "the compiler (${CMAKE_CXX_COMPILER}) cannot build libFuzzer targets: "
                      "use clang++ (Debian: clang, libclang-rt-14-dev)")
endif()

find_package(MPI REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
pkg_check_modules(HDF5P REQUIRED IMPORTED_TARGET hdf5-openmpi)
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOGeometry)

set(SAN -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
        -fno-sanitize-recover=undefined)

# Everything build_scene reaches: engine, scenes, the analysis the scenes
# construct (sensor filters, plane fits), the input layer. Left out because
# nothing before a run calls them (the linker pulled none of their objects
# into fuzz_scene) and they are a third of the build: the design-of-
# experiments statistics (response_surface.cpp alone is 2 minutes under
# ASan) and the run-time stability monitors. If build_scene ever needs one,
# the link fails naming the symbol: move the file back in.
file(GLOB SCENE_SRCS CONFIGURE_DEPENDS
     ${SEEDDEM_ROOT}/src/core/*.cpp ${SEEDDEM_ROOT}/src/contact/*.cpp
     ${SEEDDEM_ROOT}/src/geometry/*.cpp ${SEEDDEM_ROOT}/src/neighbor/*.cpp
     ${SEEDDEM_ROOT}/src/parallel/*.cpp ${SEEDDEM_ROOT}/src/engine/*.cpp
     ${SEEDDEM_ROOT}/src/scenes/*.cpp ${SEEDDEM_ROOT}/src/analysis/*.cpp)
list(FILTER SCENE_SRCS EXCLUDE REGEX
     "/analysis/(response_surface|doe_design|doe_optimize)\\.cpp$|/engine/(stability_monitor|soft_start)\\.cpp$")
# The tray scene reads its own results.h5 tables back (a restarted or
# re-analysed run), so the HDF5 layer comes in too (parallel HDF5 first, as
# in the main build: VTK and PETSc pull in the serial one).
list(APPEND SCENE_SRCS ${SEEDDEM_ROOT}/src/io/input_tree.cpp
     ${SEEDDEM_ROOT}/src/io/output_plan.cpp ${SEEDDEM_ROOT}/src/io/stl_reader.cpp
     ${SEEDDEM_ROOT}/src/io/hdf5_output.cpp ${SEEDDEM_ROOT}/src/io/output_error.cpp
     ${SEEDDEM_ROOT}/src/io/xdmf_index.cpp)

add_executable(fuzz_scene fuzz_scene.cpp ${SCENE_SRCS})
target_link_libraries(fuzz_scene PRIVATE PkgConfig::HDF5P MPI::MPI_CXX Eigen3::Eigen yaml-cpp PkgConfig::PETSC
                      Boost::boost nlohmann_json::nlohmann_json ${VTK_LIBRARIES})
# The STL reader alone: one source file, so this harness builds in seconds.
add_executable(fuzz_stl fuzz_stl.cpp ${SEEDDEM_ROOT}/src/io/stl_reader.cpp)
target_link_libraries(fuzz_stl PRIVATE Eigen3::Eigen ${VTK_LIBRARIES})
# The design-of-experiments CSV table: its parser alone (Eigen headers only).
add_executable(fuzz_doe_table fuzz_doe_table.cpp ${SEEDDEM_ROOT}/src/analysis/doe_design.cpp)
target_link_libraries(fuzz_doe_table PRIVATE Eigen3::Eigen)
# The checkpoint validator alone (issue 23): two source files; the harness
# writes its base checkpoints itself through the HDF5 C API.
add_executable(fuzz_checkpoint fuzz_checkpoint.cpp ${SEEDDEM_ROOT}/src/io/checkpoint_validation.cpp)
target_link_libraries(fuzz_checkpoint PRIVATE PkgConfig::HDF5P MPI::MPI_CXX Eigen3::Eigen)
foreach(h fuzz_scene fuzz_stl fuzz_doe_table fuzz_checkpoint)
  target_include_directories(${h} PRIVATE ${SEEDDEM_ROOT}/src)
  target_compile_options(${h} PRIVATE ${_fuzz_flags} ${SAN})
  target_link_options(${h} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
