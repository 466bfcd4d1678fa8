// RAII handle, the per-call guard, and HDF5 error text for Status messages.
#include "h5_internal.hpp"

namespace grainfit::h5 {

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    close();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

bool Handle::close() {
  if (!valid()) return true;
  const herr_t r = closer_(id_);
  id_ = H5I_INVALID_HID;
  return r >= 0;
}

namespace {
// Recursive so that one entry point may call another without deadlocking.
std::recursive_mutex& library_mutex() {
  static std::recursive_mutex m;
  return m;
}
}  // namespace

CallGuard::CallGuard() : lock_(library_mutex()) {
  H5Eget_auto2(H5E_DEFAULT, &saved_func_, &saved_data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

CallGuard::~CallGuard() { H5Eset_auto2(H5E_DEFAULT, saved_func_, saved_data_); }

namespace {
herr_t keep_innermost(unsigned /*n*/, const H5E_error2_t* err, void* out) {
  // Walking downward visits the API function first and the root cause last.
  if (err != nullptr && err->desc != nullptr && err->desc[0] != '\0')
    *static_cast<std::string*>(out) = err->desc;
  return 0;
}
}  // namespace

std::string stack_detail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, keep_innermost, &detail);
  return detail;
}

std::string Context::at(const std::string& name) const {
  return file + ": " + (group == "/" ? "" : group) + "/" + name;
}

Status io_error(const std::string& where, const std::string& what) {
  const std::string detail = stack_detail();
  return Status::Error(ErrorCode::kIo, where + ": " + what + (detail.empty() ? "" : " (HDF5: " + detail + ")"));
}

Status content_error(const std::string& where, const std::string& what) {
  return Status::Error(ErrorCode::kIo, where + ": " + what);
}

}  // namespace grainfit::h5
