grainfit_add_tests(LIBS grainfit::calibrate)
