// PNG output through libpng. The file appears under its final name only once it is complete:
// it is written to path + ".tmp" and renamed, so a reader (or a crash, or a full disk) never sees
// a truncated figure, and every failure removes the temporary again.
#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "grainfit/plot/png_plot.hpp"

namespace grainfit::plot {
namespace {

// libpng reports errors by longjmp, which must not cross frames holding C++ objects with
// destructors; the state it touches is therefore a plain C struct.
struct PngErrorState {
  char message[256];
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof state->message, "%s", message ? message : "unknown libpng error");
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}  // warnings must not reach stderr of a tool

// Encodes the rows into file. Only trivially destructible objects live in this frame.
bool encode(std::FILE* file, int width, int height, png_bytepp rows, PngErrorState* state) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, state, on_png_error, on_png_warning);
  if (png == nullptr) {
    std::snprintf(state->message, sizeof state->message, "libpng could not be initialised");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    std::snprintf(state->message, sizeof state->message, "libpng could not be initialised");
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

Status io_error(const std::string& path, const std::string& why) {
  return Status::Error(ErrorCode::kIo, "cannot write PNG '" + path + "': " + why);
}

}  // namespace

Status write_png(const Image& image, const std::string& path) {
  if (path.empty()) return Status::Error(ErrorCode::kIo, "cannot write PNG: the path is empty");
  if (image.width() <= 0 || image.height() <= 0)
    return Status::Invalid("cannot write an empty image to '" + path + "'");
  std::error_code ec;
  // Checked up front: fopen on path + ".tmp" would succeed next to a directory and only the
  // final rename would fail, after all the encoding work.
  if (std::filesystem::is_directory(path, ec)) return io_error(path, "it is a directory");

  const std::string temporary = path + ".tmp";
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) return io_error(path, "cannot create '" + temporary + "': " + std::strerror(errno));

  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height()));
  // libpng takes non-const row pointers but only reads them when writing.
  auto* base = const_cast<png_bytep>(image.bytes().data());
  for (std::size_t y = 0; y < rows.size(); ++y) rows[y] = base + y * static_cast<std::size_t>(image.width()) * 3;

  PngErrorState state{};
  const bool encoded = encode(file, image.width(), image.height(), rows.data(), &state);
  // A full disk may only show when the buffered tail is flushed or the file closed.
  bool finished = std::fflush(file) == 0;
  int finish_errno = finished ? 0 : errno;
  if (std::fclose(file) != 0 && finished) {
    finished = false;
    finish_errno = errno;
  }
  if (!encoded || !finished) {
    std::filesystem::remove(temporary, ec);
    if (!encoded) return io_error(path, state.message);
    return io_error(path, "cannot finish '" + temporary + "': " + std::strerror(finish_errno));
  }
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(temporary, ec);
    return io_error(path, "cannot rename '" + temporary + "' onto it: " + why);
  }
  return Status::Ok();
}

}  // namespace grainfit::plot
