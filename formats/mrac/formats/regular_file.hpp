// Input files read whole (robot config, URDF, parameter file) or streamed (clips, hashes): only
// regular files, and never more than a limit. A device (/dev/zero), a FIFO or a folder given as a
// file is refused before any read: a FIFO would block the open, /dev/zero never ends.
#pragma once

#include <cstddef>
#include <string>

namespace mrac::formats {

/// Why `path` cannot be read as a regular file (following symbolic links), "" when it can:
/// "no such file", "a FIFO, not a regular file", "a device, not a regular file", "a folder, not a file",
/// "a symbolic link loop", ... (without the path).
std::string notRegularFileReason(const std::string& path);

/// Reads the regular file `path` whole into `text` when it holds at most `limit` bytes (at most
/// limit + 1 bytes are read, whatever the file claims). Returns false and sets `error` (without the
/// path) when it is not a regular file, cannot be opened or read, or holds more than `limit` bytes.
bool readRegularFile(const std::string& path, std::size_t limit, std::string& text, std::string& error);

}  // namespace mrac::formats
