// SHA-256 (FIPS 180-4) of files and strings, hex encoded: input hashes recorded in every output.
#pragma once

#include <string>

namespace mrac::formats {

std::string sha256Hex(const std::string& bytes);
/// Hash of a file's contents; throws std::runtime_error naming the file when it cannot be read.
std::string sha256File(const std::string& path);

}  // namespace mrac::formats
