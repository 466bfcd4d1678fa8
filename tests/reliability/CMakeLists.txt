# Reliability: malformed inputs to both commands (issue 7). The tests run the real binaries.
grainfit_add_tests(LIBS grainfit::calibrate)
if(TARGET test_bad_inputs)
  add_dependencies(test_bad_inputs dem calibrate)
  target_compile_definitions(test_bad_inputs PRIVATE GRAINFIT_DEM_BINARY="$<TARGET_FILE:dem>"
                                                     GRAINFIT_CALIBRATE_BINARY="$<TARGET_FILE:calibrate>")
endif()
