grainfit_add_tests(LIBS grainfit::hdf5)
