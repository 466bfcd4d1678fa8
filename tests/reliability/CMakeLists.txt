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
if(TARGET test_bench_options)
  add_dependencies(test_bench_options bench_step)
  target_compile_definitions(test_bench_options PRIVATE GRAINFIT_BENCH_BINARY="$<TARGET_FILE:bench_step>")
endif()
