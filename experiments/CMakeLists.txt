# bench_step and core_latency measure threads (README, "Two threads").
find_package(Threads REQUIRED)
add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE grainfit::core Threads::Threads)
if(TARGET CLI11::CLI11)
  target_link_libraries(bench_step PRIVATE CLI11::CLI11)
endif()
add_executable(timestep_study timestep_study.cpp)
target_link_libraries(timestep_study PRIVATE grainfit::core)
# Under mpirun its materials run over calibrate's MPI pool (the one pool implementation).
if(EXISTS ${PROJECT_SOURCE_DIR}/calibrate/CMakeLists.txt)
  target_link_libraries(timestep_study PRIVATE grainfit::calibrate)
  target_compile_definitions(timestep_study PRIVATE GRAINFIT_STUDY_POOL=1)
endif()

# The optimiser study of issue 6: NLopt's local methods on the raw DEM misfit against calibrate.
# It needs the calibrate library (optional in the tree) and NLopt directly, which that library
# links privately.
if(EXISTS ${PROJECT_SOURCE_DIR}/calibrate/CMakeLists.txt)
  find_package(NLopt REQUIRED)
  add_executable(optimiser_study optimiser_study.cpp)
  target_link_libraries(optimiser_study PRIVATE grainfit::calibrate NLopt::nlopt)
  if(TARGET CLI11::CLI11)
    target_link_libraries(optimiser_study PRIVATE CLI11::CLI11)
  endif()
  # Issue 11's coverage experiment: calibrate's intervals against a synthetic sand's truth.
  add_executable(coverage_study coverage_study.cpp)
  target_link_libraries(coverage_study PRIVATE grainfit::calibrate)
  if(TARGET CLI11::CLI11)
    target_link_libraries(coverage_study PRIVATE CLI11::CLI11)
  endif()
endif()

# Cache-line transfer time between two CPUs (README, "Two threads"): what a threaded step pays for
# every line one thread writes and the other reads.
add_executable(core_latency core_latency.cpp)
target_link_libraries(core_latency PRIVATE Threads::Threads)

# What the boundary of a two-thread step costs when its particles' lines move in place, through
# a packed mailbox written past the cache, or through one written with ordinary stores, against
# the same work on one CPU (README, "Two threads"). x86 only: non-temporal stores, pause.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  add_executable(exchange_cost exchange_cost.cpp)
  target_link_libraries(exchange_cost PRIVATE Threads::Threads)
endif()
