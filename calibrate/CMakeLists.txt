find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
file(GLOB calibrate_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(grainfit_calibrate ${calibrate_sources})
add_library(grainfit::calibrate ALIAS grainfit_calibrate)
target_include_directories(grainfit_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grainfit_calibrate PUBLIC grainfit::scene grainfit::hdf5 grainfit::plot nlohmann_json::nlohmann_json
                      PRIVATE Ceres::ceres NLopt::nlopt)

# The MPI evaluation pool (src/mpi_pool.cpp). GRAINFIT_MPI is on by default, and then MPI must be
# there: CI installs Open MPI through scripts/deps.sh and must build and test the pool, so a
# missing MPI stops the configure instead of quietly dropping it. -DGRAINFIT_MPI=OFF builds the
# serial program (the pool is then a pool of one). MPI stays a private dependency: no public
# header includes mpi.h.
if(GRAINFIT_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "GRAINFIT_MPI is ON but no MPI (C++) was found: run scripts/deps.sh (Debian's "
                        "openmpi-bin and libopenmpi-dev), or configure with -DGRAINFIT_MPI=OFF for the serial build")
  endif()
  target_link_libraries(grainfit_calibrate PRIVATE MPI::MPI_CXX)
  target_compile_definitions(grainfit_calibrate PRIVATE GRAINFIT_HAS_MPI=1)
  message(STATUS "grainfit: MPI evaluation pool built (GRAINFIT_MPI; MPI ${MPI_CXX_VERSION}, ${MPIEXEC_EXECUTABLE})")
  set(GRAINFIT_MPIEXEC "${MPIEXEC_EXECUTABLE}" CACHE INTERNAL "mpirun the MPI tests use")
else()
  message(STATUS "grainfit: MPI evaluation pool not built (GRAINFIT_MPI=OFF): calibrate is serial only")
  set(GRAINFIT_MPIEXEC "" CACHE INTERNAL "mpirun the MPI tests use")
endif()

# The `calibrate` command.
add_executable(calibrate main.cpp)
target_link_libraries(calibrate PRIVATE grainfit::calibrate)
if(TARGET CLI11::CLI11)
  target_link_libraries(calibrate PRIVATE CLI11::CLI11)
endif()
