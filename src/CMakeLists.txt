# One library per concern; data flows core -> contact/geometry/neighbor/parallel
# -> engine -> scenes -> io -> app (see ../docs/architecture.md). Sources are
# globbed per folder so that adding a contact law or a scene is one file.
function(seeddem_library name folder)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_library(${name} STATIC ${_srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                            ${CMAKE_BINARY_DIR}/generated)
endfunction()

# The DEM engine: particle storage, contact laws, walls, neighbour lists,
# decomposition and the step loop. Heavy third-party headers stay out of it.
file(GLOB ENGINE_SRCS CONFIGURE_DEPENDS
     core/*.cpp contact/*.cpp geometry/*.cpp neighbor/*.cpp parallel/*.cpp engine/*.cpp)
add_library(seeddem_engine STATIC ${ENGINE_SRCS})
target_include_directories(seeddem_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                 ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(seeddem_engine PUBLIC MPI::MPI_CXX Eigen3::Eigen)
# The engine never reads errno after a math call: without errno the square
# roots of the contact kernels are one instruction instead of a test and a
# call path (results are identical: IEEE sqrt either way).
target_compile_options(seeddem_engine PRIVATE -fno-math-errno)

# Statistics: filters, plane fits, Kalman, corrections, CCD/ANOVA. Stands alone
# (no engine), uses PETSc for least squares and Boost.Math for distributions.
seeddem_library(seeddem_analysis analysis)
target_link_libraries(seeddem_analysis PUBLIC Eigen3::Eigen MPI::MPI_CXX
                      PRIVATE PkgConfig::PETSC Boost::boost nlohmann_json::nlohmann_json)

# Input (YAML), output (HDF5, VTK, summary), STL reading.
seeddem_library(seeddem_io io)
target_link_libraries(seeddem_io PUBLIC seeddem_engine yaml-cpp
                      PRIVATE PkgConfig::HDF5P ${VTK_LIBRARIES} nlohmann_json::nlohmann_json)

# Scenes: build geometry, particles and machine from the parsed input.
seeddem_library(seeddem_scenes scenes)
target_link_libraries(seeddem_scenes PUBLIC seeddem_engine seeddem_io seeddem_analysis
                      PRIVATE nlohmann_json::nlohmann_json)

file(GLOB APP_SRCS CONFIGURE_DEPENDS app/*.cpp)
add_executable(seeddem ${APP_SRCS})
target_link_libraries(seeddem PRIVATE seeddem_scenes seeddem_io seeddem_analysis
                      seeddem_engine CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(seeddem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
add_dependencies(seeddem seeddem_version)
