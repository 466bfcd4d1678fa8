#pragma once
// Private to grainfit_hdf5: RAII handles, the call guard, and the small typed read/write helpers
// the packing and table files are built from. Not installed, not included by users.
#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "grainfit/hdf5/hdf5_io.hpp"
#include "grainfit/material.hpp"
#include "grainfit/status.hpp"
#include "grainfit/vec3.hpp"

namespace grainfit::h5 {

// ---- h5_handle.cpp -------------------------------------------------------------------------

/// Owns one HDF5 identifier and closes it with the matching H5?close on destruction, so every
/// early return closes what was opened. Move-only.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { close(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Closes now; false when HDF5 reported a failure (for a file: data may not be on disk).
  bool close();

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

/// Held by every public entry point for the whole call: serialises HDF5 use across threads
/// (the library is not reentrant in every build) and switches HDF5's automatic error printing
/// off, restoring the caller's handler afterwards, so errors reach the caller only as Status.
class CallGuard {
 public:
  CallGuard();
  ~CallGuard();
  CallGuard(const CallGuard&) = delete;
  CallGuard& operator=(const CallGuard&) = delete;

 private:
  std::unique_lock<std::recursive_mutex> lock_;
  H5E_auto2_t saved_func_ = nullptr;
  void* saved_data_ = nullptr;
};

/// The innermost description on HDF5's error stack (e.g. "file signature not found"), or "".
/// Must be called right after the failing call: the next API call clears the stack.
std::string stack_detail();

/// Where an object lives, for messages: "<file>: <group>/<name>".
struct Context {
  std::string file;
  std::string group;  ///< normalised, starts with '/'
  std::string at(const std::string& name) const;
  std::string here() const { return file + ": " + group; }
  Context sub(const std::string& name) const { return {file, group + "/" + name}; }
};

/// kIo error "<where>: <what> (HDF5: <detail>)" after a failed HDF5 call; reads the HDF5
/// stack, so call it at once.
Status io_error(const std::string& where, const std::string& what);
/// kIo error "<where>: <what>" for content that HDF5 read fine but that is malformed.
Status content_error(const std::string& where, const std::string& what);

// ---- h5_file.cpp ---------------------------------------------------------------------------

/// "/a/b" from "a/b" or "/a/b"; rejects "", "/", empty, "." or ".." components, trailing '/'.
Result<std::string> normalize_group(const std::string& group);
/// Opens an existing file read-write or creates a new one.
Result<Handle> open_for_write(const std::string& path);
/// Creates (truncating) a file.
Result<Handle> create_fresh(const std::string& path);
Result<Handle> open_for_read(const std::string& path);
/// Deletes `ctx.group` if present, then creates it (and its missing parents).
Result<Handle> replace_group(hid_t file, const Context& ctx);
/// Deletes `ctx.group` if present, ignoring failures (clean-up after a failed write).
void remove_group_quietly(hid_t file, const std::string& group);
/// Opens the group at `path` (absolute, or relative to `loc`); "no such group" when absent.
Result<Handle> open_group(hid_t loc, const std::string& path, const std::string& where);
Result<Handle> create_group(hid_t loc, const std::string& name, const std::string& where);
/// Closes a file written to and reports a failed flush.
Status close_written_file(Handle& file, const std::string& path);

// ---- h5_dataset.cpp ------------------------------------------------------------------------

/// Element types of the datasets: file and memory types are the native ones.
template <class T> struct Native;
template <> struct Native<double> { static hid_t type() { return H5T_NATIVE_DOUBLE; } static constexpr H5T_class_t cls = H5T_FLOAT; };
template <> struct Native<std::uint32_t> { static hid_t type() { return H5T_NATIVE_UINT32; } static constexpr H5T_class_t cls = H5T_INTEGER; };
template <> struct Native<std::uint8_t> { static hid_t type() { return H5T_NATIVE_UINT8; } static constexpr H5T_class_t cls = H5T_INTEGER; };
template <> struct Native<std::int8_t> { static hid_t type() { return H5T_NATIVE_INT8; } static constexpr H5T_class_t cls = H5T_INTEGER; };

/// Shape of a dataset: `rows` × `cols`, where cols == 0 means a 1-D dataset of `rows`.
struct Shape {
  std::size_t rows = 0;
  std::size_t cols = 0;
  std::size_t count() const { return cols == 0 ? rows : rows * cols; }
};

/// Writes a dataset of `shape` from `data` (count() elements of `type`) with a `unit` attribute.
Status write_dataset(hid_t loc, const Context& ctx, const std::string& name, hid_t type,
                     const void* data, Shape shape, const std::string& unit);

inline constexpr std::size_t kAnyRows = static_cast<std::size_t>(-1);

/// An opened dataset whose class and shape were checked.
struct OpenedDataset {
  Handle dataset;
  std::size_t rows = 0;
};
/// Opens `name`, checks its type class, rank (1 when cols == 0, else 2 with `cols` columns),
/// row count (unless kAnyRows), and its `unit` when it has one and `unit` is not empty.
Result<OpenedDataset> open_dataset(hid_t loc, const Context& ctx, const std::string& name,
                                   H5T_class_t cls, std::size_t cols, std::size_t rows,
                                   const std::string& unit);
/// Reads all of `d` (converted to `type`) into `out`, which has room for it.
Status read_dataset(const OpenedDataset& d, const Context& ctx, const std::string& name, hid_t type,
                    void* out, std::size_t count);

template <class T>
Status write_array(hid_t loc, const Context& ctx, const std::string& name, const std::vector<T>& v,
                   const std::string& unit) {
  return write_dataset(loc, ctx, name, Native<T>::type(), v.data(), {v.size(), 0}, unit);
}
Status write_vec3s(hid_t loc, const Context& ctx, const std::string& name, const std::vector<Vec3>& v,
                   const std::string& unit);

/// Reads a 1-D dataset; `rows` may be kAnyRows. The row count read is in out.size().
template <class T>
Status read_array(hid_t loc, const Context& ctx, const std::string& name, std::size_t rows,
                  const std::string& unit, std::vector<T>& out) {
  auto d = open_dataset(loc, ctx, name, Native<T>::cls, 0, rows, unit);
  if (!d.ok()) return d.status();
  out.assign(d.value().rows, T{});
  return read_dataset(d.value(), ctx, name, Native<T>::type(), out.data(), out.size());
}
Status read_vec3s(hid_t loc, const Context& ctx, const std::string& name, std::size_t rows,
                  const std::string& unit, std::vector<Vec3>& out);

// ---- h5_attribute.cpp ----------------------------------------------------------------------

/// Attribute names that the formats use themselves; users may not set them.
bool is_reserved_attribute(const std::string& name);
/// Checks user attribute maps: non-empty names, not reserved, no name in both maps, no NUL.
Status check_user_attributes(const std::map<std::string, std::string>& text,
                             const std::map<std::string, double>& number);

Status write_string_attribute(hid_t obj, const std::string& where, const std::string& name,
                              const std::string& value);
Status write_string_list_attribute(hid_t obj, const std::string& where, const std::string& name,
                                   const std::vector<std::string>& values);
Status write_double_attribute(hid_t obj, const std::string& where, const std::string& name, double value);
Status write_int_attribute(hid_t obj, const std::string& where, const std::string& name, int value);

/// Whether `obj` has attribute `name`; false on error too.
bool has_attribute(hid_t obj, const std::string& name);
Result<std::string> read_string_attribute(hid_t obj, const std::string& where, const std::string& name);
Result<std::vector<std::string>> read_string_list_attribute(hid_t obj, const std::string& where,
                                                            const std::string& name);
/// A scalar (or one-element) float or integer attribute, as a double.
Result<double> read_number_attribute(hid_t obj, const std::string& where, const std::string& name);

/// Writes the user maps as attributes of `obj` (check_user_attributes first).
Status write_user_attributes(hid_t obj, const std::string& where,
                             const std::map<std::string, std::string>& text,
                             const std::map<std::string, double>& number);
/// Reads every non-reserved attribute of `obj`: strings into `text`, numbers into `number`;
/// an attribute of another kind (an array, a compound, ...) is an error rather than dropped.
Status read_user_attributes(hid_t obj, const std::string& where, std::map<std::string, std::string>& text,
                            std::map<std::string, double>& number);

/// Writes format = `format`, format_version = 1. Written last, so a group left half-written
/// by a crash is recognisably incomplete.
Status write_format(hid_t obj, const std::string& where, const std::string& format);
/// Checks the format marker written by write_format.
Status check_format(hid_t obj, const std::string& where, const std::string& format);

// ---- model_io.cpp --------------------------------------------------------------------------

/// Every ContactModel field as an attribute of `obj`, named as the field.
Status write_model(hid_t obj, const std::string& where, const ContactModel& m);
/// Reads all fields; a missing one is an error (a default would silently change the physics).
Result<ContactModel> read_model(hid_t obj, const std::string& where);

// ---- packing_check.cpp ---------------------------------------------------------------------

/// Checks a packing before it is written: particle arrays of one length with positive radii
/// and masses, contact arrays of one length, and every touching row with i < j < N, rows
/// sorted by (i, j) without repeats (the engine's merge walk relies on that order).
/// Messages name the array, without file or group.
Status check_packing_to_save(const Packing& p);
/// The same checks after a load, where every stored row must also carry kTouching.
Status check_loaded_packing(const Packing& p);

}  // namespace grainfit::h5
