find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
file(GLOB calibrate_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(grainfit_calibrate ${calibrate_sources})
add_library(grainfit::calibrate ALIAS grainfit_calibrate)
target_include_directories(grainfit_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grainfit_calibrate PUBLIC grainfit::scene grainfit::hdf5 grainfit::plot nlohmann_json::nlohmann_json
                      PRIVATE Ceres::ceres NLopt::nlopt)

# The `calibrate` command.
add_executable(calibrate main.cpp)
target_link_libraries(calibrate PRIVATE grainfit::calibrate)
if(TARGET CLI11::CLI11)
  target_link_libraries(calibrate PRIVATE CLI11::CLI11)
endif()
