include(GoogleTest)
set(SEEDDEM_MPIEXEC_ENV OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    OMPI_MCA_rmaps_base_oversubscribe=1)

# Unit tests: one file per source file it checks, all in one executable.
file(GLOB UNIT_SRCS CONFIGURE_DEPENDS unit/*.cpp)
add_executable(seeddem_unit_tests ${UNIT_SRCS})
target_link_libraries(seeddem_unit_tests PRIVATE seeddem_scenes seeddem_io seeddem_analysis
                      seeddem_engine GTest::gtest_main nlohmann_json::nlohmann_json
                      # the output tests read results.h5 and the VTK files back directly
                      PkgConfig::HDF5P ${VTK_LIBRARIES})
target_compile_definitions(seeddem_unit_tests PRIVATE
  SEEDDEM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SEEDDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(seeddem_unit_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "${SEEDDEM_MPIEXEC_ENV}")

# MPI tests: one executable with an MPI-aware main, run on 2 and 3 ranks.
file(GLOB MPI_SRCS CONFIGURE_DEPENDS mpi/*.cpp)
if(MPI_SRCS)
  add_executable(seeddem_mpi_tests ${MPI_SRCS})
  # The restart tests go through the run's own output layer (checkpoint
  # writing and restore_run), which lives with the application.
  target_sources(seeddem_mpi_tests PRIVATE ${CMAKE_SOURCE_DIR}/src/app/run_output.cpp)
  add_dependencies(seeddem_mpi_tests seeddem_version)
  # PkgConfig::HDF5P: the ellipsoid restart test edits a checkpoint directly.
  target_link_libraries(seeddem_mpi_tests PRIVATE seeddem_scenes seeddem_io seeddem_engine
                        GTest::gtest PkgConfig::HDF5P)
  target_compile_definitions(seeddem_mpi_tests PRIVATE
    SEEDDEM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  # 3 ranks on 2 cores is oversubscribed (slow): the long statistical run
  # is done on 2 ranks only.
  foreach(np 2 3)
    set(_filter "")
    if(np EQUAL 3)
      set(_filter "--gtest_filter=-*LongRun*")
    endif()
    add_test(NAME mpi_tests_np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe
                     $<TARGET_FILE:seeddem_mpi_tests> ${_filter})
    set_tests_properties(mpi_tests_np${np} PROPERTIES ENVIRONMENT "${SEEDDEM_MPIEXEC_ENV}"
                         PROCESSORS ${np} TIMEOUT 600)
  endforeach()
  # The recursive bisection on the rank counts slabs do not make unusual
  # (4: a 2 x 2 tiling; 6: uneven halves), oversubscribed on 2 cores:
  # correctness only.
  foreach(np 4 6)
    add_test(NAME mpi_tests_rcb_np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe
                     $<TARGET_FILE:seeddem_mpi_tests> --gtest_filter=*Rcb*)
    set_tests_properties(mpi_tests_rcb_np${np} PROPERTIES ENVIRONMENT "${SEEDDEM_MPIEXEC_ENV}"
                         PROCESSORS 2 TIMEOUT 600)
  endforeach()
endif()

# The layers of src/ (issue 26 item 5): folder includes only downwards, no
# VTK / PETSc / HDF5 in headers, no include cycle inside a folder; and the
# check's own proof that it can fail.
add_test(NAME layering_includes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.py
                 ${CMAKE_SOURCE_DIR}/src)
add_test(NAME layering_check_detects_violations
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering_detects.sh ${CMAKE_SOURCE_DIR})

# End-to-end tests: the seeddem executable on real inputs (shell scripts).
file(GLOB E2E_SCRIPTS CONFIGURE_DEPENDS e2e/*.sh)
foreach(script ${E2E_SCRIPTS})
  get_filename_component(tname ${script} NAME_WE)
  add_test(NAME e2e_${tname} COMMAND bash ${script} $<TARGET_FILE:seeddem> ${CMAKE_SOURCE_DIR})
  # Exit 77: skipped (e.g. the ParaView test without pvbatch).
  set_tests_properties(e2e_${tname} PROPERTIES ENVIRONMENT "${SEEDDEM_MPIEXEC_ENV}" TIMEOUT 600
                       SKIP_RETURN_CODE 77)
endforeach()

# Every input that crashed a fuzzer (tests/fuzz/regressions/) replayed through
# the normal build: a refusal (exit 2) or success, never a crash.
add_test(NAME fuzz_regressions
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay_regressions.sh $<TARGET_FILE:seeddem>
                 ${CMAKE_SOURCE_DIR})
set_tests_properties(fuzz_regressions PROPERTIES ENVIRONMENT "${SEEDDEM_MPIEXEC_ENV}" TIMEOUT 300)

# A short real libFuzzer run of each harness (ASan + UBSan), from the seed
# corpus and the regressions (tests/fuzz/short_fuzz.sh). The harnesses are
# built by the fixture test fuzz_build (clang, into build/fuzz), which ctest
# starts first (COST) so that ctest -j2 runs the other tests beside it
# (figures: tests/fuzz/README.md). Needs clang and libclang-rt-14-dev
# (scripts/install-deps.sh); without clang++ these tests are not added.
find_program(SEEDDEM_CLANGXX NAMES clang++ clang++-14)
find_program(SEEDDEM_CLANG NAMES clang clang-14)
set(SEEDDEM_FUZZ_SECONDS 60 CACHE STRING "seconds of each short libFuzzer run in ctest (0: none)")
if(SEEDDEM_CLANGXX AND SEEDDEM_CLANG AND SEEDDEM_FUZZ_SECONDS GREATER 0)
  set(_fuzz_bin ${CMAKE_BINARY_DIR}/fuzz)
  add_test(NAME fuzz_build
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/build_fuzzers.sh ${CMAKE_SOURCE_DIR}
                   ${_fuzz_bin} ${SEEDDEM_CLANGXX} ${SEEDDEM_CLANG} "${CMAKE_CXX_COMPILER_LAUNCHER}")
  set_tests_properties(fuzz_build PROPERTIES FIXTURES_SETUP fuzzers TIMEOUT 1800 COST 100000)
  # The scene harness gets the full time (the parser and validator are the
  # big surface); the three small readers half of it each.
  math(EXPR _half "(${SEEDDEM_FUZZ_SECONDS} + 1) / 2")
  foreach(h scene stl doe_table checkpoint)
    set(_s ${SEEDDEM_FUZZ_SECONDS})
    if(NOT h STREQUAL "scene")
      set(_s ${_half})
    endif()
    add_test(NAME fuzz_short_${h}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/short_fuzz.sh ${h} ${_fuzz_bin}
                     ${CMAKE_SOURCE_DIR} ${_s})
    math(EXPR _t "${_s} * 3 + 120")
    set_tests_properties(fuzz_short_${h} PROPERTIES FIXTURES_REQUIRED fuzzers TIMEOUT ${_t})
  endforeach()
else()
  message(STATUS "clang/clang++ not found (Debian: clang libclang-rt-14-dev): "
                 "no short fuzz runs in ctest")
endif()
