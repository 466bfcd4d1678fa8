# Reliability: malformed inputs to both commands (issue 7), output folders, locks, temporary
# files, progress and provenance (issue 16). The tests run the real binaries.
grainfit_add_tests(LIBS grainfit::calibrate)
foreach(t test_bad_inputs test_output_folders)
  if(TARGET ${t})
    add_dependencies(${t} dem calibrate)
    target_compile_definitions(${t} PRIVATE GRAINFIT_DEM_BINARY="$<TARGET_FILE:dem>"
                                            GRAINFIT_CALIBRATE_BINARY="$<TARGET_FILE:calibrate>")
  endif()
endforeach()
