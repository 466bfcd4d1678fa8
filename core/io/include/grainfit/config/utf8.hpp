#pragma once
// UTF-8 validation shared by every text reader: configuration files, curve files and
// database files all reach report.json, which must be valid UTF-8.
#include <cstddef>
#include <optional>
#include <string_view>

namespace grainfit::config {

/// Offset of the first byte that does not belong to a well-formed UTF-8 sequence (no overlong
/// forms, no surrogates, nothing above U+10FFFF; the Unicode standard's table 3-7), or nullopt.
/// A broken sequence is reported at its lead byte.
std::optional<std::size_t> first_invalid_utf8(std::string_view s);

}  // namespace grainfit::config
