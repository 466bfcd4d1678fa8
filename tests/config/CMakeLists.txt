grainfit_add_tests(LIBS grainfit::config)
