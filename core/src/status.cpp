#include "grainfit/status.hpp"

#include <sstream>

namespace grainfit {

Status out_of_range(const char* where, const char* field, double value, const char* allowed) {
  std::ostringstream s;
  s << where << ": " << field << " = " << value << " is out of range; allowed: " << allowed;
  return Status::Invalid(s.str());
}

}  // namespace grainfit
