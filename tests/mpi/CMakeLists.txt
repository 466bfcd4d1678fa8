# `calibrate` under mpirun. Built whenever GRAINFIT_MPI is on, which (calibrate/CMakeLists.txt)
# requires MPI: so CI, which installs Open MPI, always runs these, and a missing MPI fails the
# configure rather than skipping them.
if(GRAINFIT_MPI AND TARGET calibrate)
  grainfit_add_tests(LIBS nlohmann_json::nlohmann_json)
  add_dependencies(test_mpi_cli calibrate)
  target_compile_definitions(test_mpi_cli PRIVATE GRAINFIT_CALIBRATE_BINARY="$<TARGET_FILE:calibrate>"
                                                  GRAINFIT_MPIEXEC="${GRAINFIT_MPIEXEC}")
endif()
