grainfit_add_tests(LIBS grainfit::core)
