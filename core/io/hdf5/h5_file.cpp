// Files and groups: open-or-create, group paths, replacing a group.
#include <filesystem>
#include <system_error>

#include "h5_internal.hpp"

namespace grainfit::h5 {
namespace {

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t end = path.find('/', start);
    const std::size_t stop = end == std::string::npos ? path.size() : end;
    parts.push_back(path.substr(start, stop - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return parts;
}

// H5Lexists only looks at the last component and fails when a parent is missing, so the
// path is checked one component at a time.
bool link_exists(hid_t loc, const std::string& path) {
  const bool absolute = !path.empty() && path[0] == '/';
  std::string prefix;
  for (const std::string& part : split_path(absolute ? path.substr(1) : path)) {
    prefix += (absolute || !prefix.empty() ? "/" : "") + part;
    if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

Handle file_access_list() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // The 1.8 object format stores many or large attributes densely (the 1.6 one caps an
  // object's attributes at 64 KiB) and every reader of the last 15 years opens it.
  if (fapl.valid()) H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  return fapl;
}

bool file_exists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

}  // namespace

Result<std::string> normalize_group(const std::string& group) {
  const std::string body = !group.empty() && group[0] == '/' ? group.substr(1) : group;
  if (body.empty()) return Status::Invalid("group '" + group + "': give a group below the root, e.g. /packing");
  for (const std::string& part : split_path(body))
    if (part.empty() || part == "." || part == "..")
      return Status::Invalid("group '" + group + "': empty, '.' or '..' component");
  return "/" + body;
}

Result<Handle> open_for_write(const std::string& path) {
  Handle fapl = file_access_list();
  if (file_exists(path)) {
    Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get()), H5Fclose);
    if (!f.valid()) return io_error(path, "cannot open for writing: not an HDF5 file, or not writable");
    return f;
  }
  Handle f(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get()), H5Fclose);
  if (!f.valid()) return io_error(path, "cannot create the file");
  return f;
}

Result<Handle> create_fresh(const std::string& path) {
  Handle fapl = file_access_list();
  Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
  if (!f.valid()) return io_error(path, "cannot create the file");
  return f;
}

Result<Handle> open_for_read(const std::string& path) {
  if (!file_exists(path)) return content_error(path, "no such file");
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) return io_error(path, "cannot open: not an HDF5 file, or not readable");
  return f;
}

Result<Handle> replace_group(hid_t file, const Context& ctx) {
  if (link_exists(file, ctx.group) && H5Ldelete(file, ctx.group.c_str(), H5P_DEFAULT) < 0)
    return io_error(ctx.here(), "cannot remove the existing group");
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  if (!lcpl.valid() || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0)
    return io_error(ctx.here(), "cannot set up group creation");
  Handle g(H5Gcreate2(file, ctx.group.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.valid()) return io_error(ctx.here(), "cannot create the group");
  return g;
}

void remove_group_quietly(hid_t file, const std::string& group) {
  if (link_exists(file, group)) H5Ldelete(file, group.c_str(), H5P_DEFAULT);
}

Result<Handle> open_group(hid_t loc, const std::string& path, const std::string& where) {
  if (!link_exists(loc, path)) return content_error(where, "no such group");
  Handle g(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.valid()) return io_error(where, "cannot open as a group");
  return g;
}

Result<Handle> create_group(hid_t loc, const std::string& name, const std::string& where) {
  Handle g(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.valid()) return io_error(where, "cannot create the group");
  return g;
}

Status close_written_file(Handle& file, const std::string& path) {
  if (!file.close()) return io_error(path, "closing the file failed; its data may be incomplete");
  return Status::Ok();
}

}  // namespace grainfit::h5
