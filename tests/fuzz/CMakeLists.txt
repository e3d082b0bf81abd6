# libFuzzer harnesses (issue 10): the scene YAML parser and validator
# (InputNode + build_scene, up to the point before a run) and the STL reader.
# A separate project because it must be built with clang and
# -fsanitize=fuzzer,address,undefined; the main build adds it with
# -DSEEDDEM_BUILD_FUZZERS=ON (ExternalProject, only when clang++ is found),
# or build it directly:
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
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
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
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOGeometry)

set(SAN -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
        -fno-sanitize-recover=undefined)
# Everything build_scene reaches: engine, scenes, analysis, the input layer.
file(GLOB FUZZ_LIB_SRCS
     ${SEEDDEM_ROOT}/src/core/*.cpp ${SEEDDEM_ROOT}/src/contact/*.cpp
     ${SEEDDEM_ROOT}/src/geometry/*.cpp ${SEEDDEM_ROOT}/src/neighbor/*.cpp
     ${SEEDDEM_ROOT}/src/parallel/*.cpp ${SEEDDEM_ROOT}/src/engine/*.cpp
     ${SEEDDEM_ROOT}/src/scenes/*.cpp ${SEEDDEM_ROOT}/src/analysis/*.cpp)
list(APPEND FUZZ_LIB_SRCS ${SEEDDEM_ROOT}/src/io/input_tree.cpp
     ${SEEDDEM_ROOT}/src/io/output_plan.cpp ${SEEDDEM_ROOT}/src/io/stl_reader.cpp)
add_library(seeddem_fuzzlib STATIC ${FUZZ_LIB_SRCS})
target_include_directories(seeddem_fuzzlib PUBLIC ${SEEDDEM_ROOT}/src)
target_compile_options(seeddem_fuzzlib PUBLIC ${SAN})
target_link_libraries(seeddem_fuzzlib PUBLIC MPI::MPI_CXX Eigen3::Eigen yaml-cpp
                      PkgConfig::PETSC Boost::boost nlohmann_json::nlohmann_json ${VTK_LIBRARIES})

foreach(h fuzz_scene fuzz_stl)
  add_executable(${h} ${h}.cpp)
  target_link_libraries(${h} PRIVATE seeddem_fuzzlib)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
