#include <gtest/gtest.h>
#include "grainfit/simulation.hpp"
TEST(Smoke, Builds) { SUCCEED(); }
