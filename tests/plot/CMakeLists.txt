grainfit_add_tests(LIBS grainfit::plot PNG::PNG)
