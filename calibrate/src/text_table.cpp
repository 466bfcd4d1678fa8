// Text helpers the two curve readers share: trimming, file:line:column locations, reading a file
// as checked UTF-8 lines, splitting a CSV line, and parsing a finite number.
#include "text_table.hpp"

#include "grainfit/config/json_reader.hpp"
#include "grainfit/config/utf8.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <system_error>

namespace grainfit::calibrate::detail {

namespace fs = std::filesystem;

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

std::string at_line(const std::string& file, std::size_t line) { return file + ": line " + std::to_string(line); }

std::string at_cell(const std::string& file, std::size_t line, std::size_t column, std::string_view name) {
  return at_line(file, line) + ", column " + std::to_string(column + 1) + " (" + std::string(name) + ")";
}

Result<std::vector<Line>> read_lines(const std::string& path) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (!fs::exists(st)) return Status::Error(ErrorCode::kIo, path + ": cannot read: " + config::unreadable_reason(path));
  if (fs::is_directory(st)) return Status::Error(ErrorCode::kIo, path + ": is a directory; expected a curve file");
  // A device or a pipe ("file": "/dev/zero") could be read without end.
  if (!fs::is_regular_file(st))
    return Status::Error(ErrorCode::kIo,
                         path + ": is not a regular file (a device, pipe or socket); expected a curve file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(ErrorCode::kIo, path + ": cannot open for reading");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::Error(ErrorCode::kIo, path + ": read error");
  if (text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);  // a UTF-8 byte order mark
  if (trim(text).empty()) return Status::Invalid(path + ": file is empty");
  if (const auto bad = config::first_invalid_utf8(text)) {
    std::size_t line = 1, column = 1;  // column in characters: continuation bytes do not start one
    for (std::size_t i = 0; i < *bad; ++i) {
      if (text[i] == '\n') ++line, column = 1;
      else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) ++column;
    }
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(text[*bad]));
    return Status::Invalid(at_line(path, line) + ", column " + std::to_string(column) + ": invalid UTF-8: byte " +
                           byte + " is not part of a valid UTF-8 character; save the file as UTF-8");
  }

  std::vector<Line> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();  // files written on Windows
    lines.push_back({lines.size() + 1, std::move(line)});
    start = end + 1;
  }
  return lines;
}

bool split_csv(std::string_view line, std::vector<std::string>& fields, std::string& error) {
  fields.clear();
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::string field;
    if (i < line.size() && line[i] == '"') {
      ++i;
      bool closed = false;
      while (i < line.size()) {
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          closed = true;
          break;
        }
        field += line[i++];
      }
      if (!closed) {
        error = "unterminated quoted field in column " + std::to_string(fields.size() + 1);
        return false;
      }
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < line.size() && line[i] != ',') {
        error = "text after the closing quote in column " + std::to_string(fields.size() + 1);
        return false;
      }
    } else {
      const std::size_t end = std::min(line.find(',', i), line.size());
      field = std::string(trim(line.substr(i, end - i)));
      i = end;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) return true;
    ++i;  // the comma
  }
}

std::string number_problem(std::string_view text, double& out) {
  text = trim(text);
  if (text.empty()) return "empty value; expected a finite number";
  std::string_view digits = text;
  if (digits.front() == '+') digits.remove_prefix(1);  // from_chars does not take a plus sign
  const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), out);
  std::string quoted = "'";  // built by appends: GCC 12's -Wrestrict misfires on "'" + string + "'"
  quoted += text;
  quoted += "'";
  if (r.ec == std::errc::result_out_of_range)
    return quoted + " is out of the range of a double; expected a finite number";
  if (r.ec != std::errc() || r.ptr != digits.data() + digits.size())
    return quoted + " is not a number; expected a finite number";
  if (!std::isfinite(out)) return quoted + " is not a finite number";
  return {};
}

}  // namespace grainfit::calibrate::detail
