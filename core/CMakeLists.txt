add_library(grainfit_core
  src/particles.cpp
  src/cell.cpp
  src/material.cpp
  src/contacts.cpp
  src/neighbors.cpp
  src/contact_law_simd.cpp
  src/forces.cpp
  src/integrator.cpp
  src/timestep.cpp
  src/measure.cpp
  src/simulation.cpp
  src/servo.cpp
  src/sample.cpp
  src/preparation.cpp
  src/paths.cpp
  src/paths/drained.cpp
  src/paths/undrained.cpp
  src/paths/constant_q.cpp
  src/state_hash.cpp
  src/status.cpp
  src/team_barrier.cpp
  src/worker_team.cpp
)
add_library(grainfit::core ALIAS grainfit_core)
target_include_directories(grainfit_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# grainfit/build_info.hpp: version, git commit, build type and flags (see cmake/build_info.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/build_info.cmake)
target_include_directories(grainfit_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
find_package(Threads REQUIRED)
target_link_libraries(grainfit_core PUBLIC OpenMP::OpenMP_CXX Threads::Threads)

# Input/output around the engine, in core/io/ (sources in io/<library>/, public headers in
# io/include/grainfit/<library>/), each a small library of its own so the engine (src/, include/)
# links none of them: PNG/SVG charts (libpng, cairo when found), strict JSON reading
# (nlohmann-json), HDF5 packings/histories, and the scene schema with one scene run.
function(grainfit_io_library name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/${folder}/*.cpp)
  if(sources)
    add_library(${name} ${sources})
    add_library(grainfit::${folder} ALIAS ${name})
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/io/include)
    target_link_libraries(${name} PUBLIC ${ARGN})
  endif()
endfunction()
grainfit_io_library(grainfit_plot plot PNG::PNG)
# Charts through cairo when it is there (Debian's libcairo2-dev, which scripts/deps.sh installs,
# and fonts-dejavu-core for the type): anti-aliased, DejaVu Sans, PNG and SVG. Without it the
# built-in bitmap renderer (libpng only, PNG only) draws the same figures. The cairo canvas lives
# in io/plot/cairo/, outside the folder glob above, and cairo stays a private dependency.
option(GRAINFIT_CAIRO "Draw charts with cairo when it is found (else the built-in bitmap renderer)" ON)
if(GRAINFIT_CAIRO)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(CAIRO QUIET IMPORTED_TARGET cairo)
  endif()
endif()
if(GRAINFIT_CAIRO AND CAIRO_FOUND)
  target_sources(grainfit_plot PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/io/plot/cairo/cairo_canvas.cpp)
  target_link_libraries(grainfit_plot PRIVATE PkgConfig::CAIRO)
  target_compile_definitions(grainfit_plot PRIVATE GRAINFIT_HAS_CAIRO=1)
  message(STATUS "grainfit: charts drawn with cairo ${CAIRO_VERSION} (anti-aliased, DejaVu Sans; PNG and SVG)")
elseif(GRAINFIT_CAIRO)
  message(STATUS "grainfit: charts drawn with the built-in bitmap renderer (cairo not found: PNG only; "
                 "scripts/deps.sh installs libcairo2-dev)")
else()
  message(STATUS "grainfit: charts drawn with the built-in bitmap renderer (GRAINFIT_CAIRO=OFF: PNG only)")
endif()
grainfit_io_library(grainfit_config config grainfit::core nlohmann_json::nlohmann_json)
grainfit_io_library(grainfit_hdf5 hdf5 grainfit::core hdf5::hdf5)
# The scene schema, plus one scene run (run_scene: the packing it may start from) and the files
# `dem run` writes (run_outputs: history.h5 and curves.png), shared by `dem` and the Python module.
grainfit_io_library(grainfit_scene scene grainfit::config grainfit::core grainfit::hdf5 grainfit::plot)

# The `dem` command: one virtual laboratory test from a scene file.
file(GLOB dem_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
add_executable(dem ${dem_sources})
target_link_libraries(dem PRIVATE grainfit::scene grainfit::hdf5 grainfit::plot)
if(TARGET CLI11::CLI11)
  target_link_libraries(dem PRIVATE CLI11::CLI11)
endif()
