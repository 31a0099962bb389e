// C3D (motion-lab binary: header, parameter section, 3-D point data) → labelled marker trajectories.
//
// The file is read whole (a regular file, at most `max_file_bytes`) and every offset and count is
// checked against its size before it is used, so a hostile file gives a MocapError
// "file: byte N: what was expected", never a read past the end or an allocation larger than a few
// times the file.
//
// Layout (C3D.org, "The C3D File Format User Guide"): 512-byte blocks, numbered from 1.
//   header (block 1): byte 0 = the parameter section's first block, byte 1 = 0x50 (the key); then
//     16-bit words: points, analog samples per frame, first frame, last frame, max gap, scale
//     (float, bytes 12-15), data start block (16), analog samples per point frame (18), rate (float, 20).
//   parameters: 4 bytes (byte 3 = processor type: 84 Intel, 85 DEC, 86 MIPS; it fixes the byte order
//     and float format of the whole file, header included), then a chain of groups and parameters:
//     signed name length (negative: locked), signed group id (negative: a group, positive: a parameter
//     of that group), the name, a 16-bit offset from that word to the next item (0: the last), then
//     for a group its description, for a parameter type (-1 char, 1 byte, 2 int16, 4 float), number
//     of dimensions (0..7), the dimensions, the data (column-major), the description. The chain must
//     point strictly forwards (past the item's own data), so it cannot loop.
//   data (from the data start block): per frame, per point x, y, z and a fourth word, then the analog
//     samples (skipped). POINT:SCALE > 0: int16 values × scale; < 0: floats (already in units). The
//     fourth word's low byte is the residual, its high byte the camera mask; negative = the marker
//     was not seen in that frame (a gap). DEC stores little-endian integers and VAX F-floats (words
//     swapped, exponent bias 128 with a 0.1f mantissa: a quarter of the same bits read as IEEE); MIPS
//     is big-endian IEEE; Intel little-endian IEEE.
//
// Frames: the header's first/last frame (TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD when present:
// 32 bits, for clips past 65535 frames). Points: the header count (POINT:USED must agree). Labels:
// POINT:LABELS, then LABELS2, LABELS3, ... (trailing blanks removed; a point with no label is
// "POINT<n>", 1-based). Rate: POINT:RATE, else the header's. Units: POINT:UNITS ("mm", "cm", "m",
// "in"), converted once to metres; absent: millimetres. Analog data: ANALOG:USED channels × the
// header's samples per point frame (checked against the header's analog count) are skipped.
//
// Gaps: a run of missing frames of a marker, with a seen frame on both sides, of at most
// `max_gap_seconds` × rate frames (0.1 s: 12 frames at 120 Hz) is filled by linear interpolation
// between the two seen frames; longer gaps and missing ends stay missing. Non-finite coordinates
// count as missing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats {

struct C3dReadOptions {
  double metres_per_unit = 0.0;  // > 0: overrides POINT:UNITS
  double max_gap_seconds = 0.1;  // missing runs up to this long (rounded down to frames) are interpolated
  std::size_t max_file_bytes = std::size_t{1} << 30;  // a larger file is refused before reading (1 GiB)
};

enum class C3dProcessor { Intel = 84, Dec = 85, Mips = 86 };
const char* processorName(C3dProcessor p);

/// One parameter of the parameter section, decoded.
struct C3dParameter {
  std::string group, name;  // upper case as in the file ("POINT", "LABELS")
  int type = 0;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;  // as written (empty: a scalar)
  bool locked = false;
  long long offset = 0;  // byte offset of the item in the file
  std::vector<double> numbers;  // byte (unsigned), int16 (signed) and float values, column-major
  std::vector<std::string> strings;  // char: one string per column of the first dimension, blanks trimmed
};

/// Marker state per frame.
enum class C3dPoint : std::uint8_t { Missing = 0, Measured = 1, Interpolated = 2 };

struct C3dMarkers {
  std::string source;
  C3dProcessor processor = C3dProcessor::Intel;
  bool float_storage = false;  // POINT:SCALE < 0
  double scale = 1.0;  // POINT:SCALE (or the header's)
  double rate = 0.0;  // frames per second
  std::string units;  // POINT:UNITS as written ("mm" when absent)
  double metres_per_unit = 0.001;  // applied to the positions
  long long first_frame = 1, last_frame = 0;  // as numbered in the file
  int num_markers = 0, num_frames = 0;
  int analog_channels = 0, analog_ratio = 0;  // skipped: channels × ratio samples per frame
  int max_gap_frames = 0;  // the longest gap that was interpolated (frames)
  std::vector<std::string> labels;  // num_markers
  std::vector<Vec3> positions;  // num_frames × num_markers, frame-major, metres, file axes
  std::vector<C3dPoint> state;  // same layout
  std::vector<int> interpolated;  // per marker: frames filled by interpolation
  std::vector<int> missing;  // per marker: frames still missing
  std::vector<C3dParameter> parameters;  // file order

  const Vec3& position(int frame, int marker) const {
    return positions[static_cast<size_t>(frame) * static_cast<size_t>(num_markers) + static_cast<size_t>(marker)];
  }
  C3dPoint pointState(int frame, int marker) const {
    return state[static_cast<size_t>(frame) * static_cast<size_t>(num_markers) + static_cast<size_t>(marker)];
  }
  bool valid(int frame, int marker) const { return pointState(frame, marker) != C3dPoint::Missing; }
  /// Index of the marker labelled exactly `label`, -1 when absent.
  int markerIndex(const std::string& label) const;
  /// The parameter GROUP:NAME (case-insensitive), nullptr when absent.
  const C3dParameter* parameter(const std::string& group, const std::string& name) const;
  /// Frames filled by interpolation, all markers.
  long long interpolatedCount() const;
};

/// Reads C3D bytes held in memory; `source` names them in messages.
C3dMarkers readC3dBytes(const std::string& bytes, const std::string& source, const C3dReadOptions& options = {});
/// Reads a C3D file (a regular file of at most options.max_file_bytes). Throws MocapError.
C3dMarkers readC3dFile(const std::string& path, const C3dReadOptions& options = {});

}  // namespace mrac::formats
