#pragma once
// Mesh files in and out.
//
// Reading: binary and ASCII STL, ASCII OFF and 3MF through pickplan's own strict readers
// (assimp accepts malformed STL silently — a facet with four vertices, a missing
// `endsolid` — drops OFF faces after comment lines, and in 3MF ignores the unit and wraps
// face indices), everything else (OBJ, PLY, DAE, glTF/GLB and the other formats assimp
// knows) through assimp, with the declared unit and the face indices of COLLADA and ASCII
// PLY read by pickplan itself. Points with
// identical coordinates are merged so that triangle soups (STL, OBJ) get their topology;
// nothing else is changed — repair is a separate, explicit step.
// Writing: STL (binary), OBJ, PLY (binary little-endian), OFF.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

enum class LengthUnit { kAuto, kMetre, kCentimetre, kMillimetre, kInch, kMicron, kFoot };

/// "auto", "m", "cm", "mm", "in", "um", "ft".
std::string_view to_string(LengthUnit u);
/// Parses "auto", "m", "cm", "mm", "in", "um", "ft" (and long names); throws InputError
/// otherwise.
LengthUnit parse_length_unit(std::string_view s);
/// Metres per unit (kAuto → 1).
double metres_per_unit(LengthUnit u);

struct MeshLoadSettings {
  /// Unit of the coordinates of files that declare none. A unit the file declares always
  /// wins (3MF `unit`, millimetres when absent; COLLADA `<unit meter>`, metres when absent;
  /// glTF metres), with a warning when it differs from this one. kAuto: millimetres for STL
  /// unless the part would be under 0.5 mm, and for unitless formats (OBJ, PLY, OFF) a
  /// guess from the extent; a guess always sets unit_note.
  LengthUnit unit = LengthUnit::kAuto;
  /// Wall-clock budget for reading (s): < 0 means automatic (10 s + 10 s per MB of file),
  /// 0 means none. Formats read through assimp run in a child process that is killed when
  /// the budget ends (assimp 5.2 crashes or loops forever on some broken files).
  double timeout_s = -1;
  /// Largest mesh file read (bytes), checked before reading; files other than regular files
  /// (devices, FIFOs, sockets) are refused whatever their size. Side files assimp opens (OBJ
  /// materials, glTF buffers) are held to the same rules with kMaxInputFileBytes, and a
  /// 3MF package to kMaxInputFileBytes of inflated content.
  std::uintmax_t max_file_bytes = kMaxInputFileBytes;
  /// The caller's budget (e.g. a whole command's, loading included): when it ends while the
  /// file is read, loading stops with BudgetExceeded (the file is not to blame).
  Deadline deadline;
  /// Called about every 0.25 s while the file is read, with the seconds since loading began
  /// (a progress line); not called for reads that finish sooner.
  std::function<void(double)> progress;
};

struct MeshLoadResult {
  TriangleMesh mesh;   ///< in metres
  std::string format;  ///< "stl-binary", "stl-ascii", "obj", "off", "3mf", ...
  LengthUnit unit_assumed = LengthUnit::kMetre;  ///< the unit the file was read in
  bool unit_guessed = false;                     ///< true when kAuto had to guess
  std::string unit_declared;           ///< how the file states its unit (`3MF unit="centimeter"`),
                                       ///< empty when the format has none
  std::size_t file_vertices = 0;       ///< vertices as stored (before merging identical points)
  std::size_t file_triangles = 0;      ///< triangles after triangulating polygons
  std::size_t merged_vertices = 0;     ///< vertices merged because their coordinates were equal
  std::size_t ignored_primitives = 0;  ///< points and lines skipped
  std::vector<std::string> warnings;   ///< about the file's content, one line each, prefixed
                                       ///< with the file name (facet normals, merged points)
  std::string unit_note;               ///< set when the unit was guessed: what and why
  /// Set when the part's largest extent (in metres) is under 3 mm or over 2.5 m, which no
  /// hand picks: the unit is probably wrong. Says the unit read and the one that fits.
  std::string size_warning;
  double load_time_s = 0;
};

/// Loads a mesh file. Throws InputError (message starts with the path) when the file is
/// missing, empty, malformed or holds no triangles.
MeshLoadResult load_mesh(const std::filesystem::path& path, const MeshLoadSettings& settings = {});

/// Same, from bytes in memory; `format` is a file extension ("stl", "obj", ...), `name` is
/// used in messages. Formats that reference other files (OBJ materials, glTF buffers) read
/// only what is in the buffer.
MeshLoadResult load_mesh_from_memory(std::span<const std::uint8_t> bytes, std::string_view format,
                                     const MeshLoadSettings& settings = {},
                                     std::string_view name = "<memory>");

/// Writes `mesh` (metres) to `path`, format from the extension (.stl .obj .ply .off),
/// coordinates converted to `unit` (kAuto = metres). Writes to a temporary file and renames
/// it, so an existing file is never left half-written. Throws InputError on failure, and
/// for NaN/Inf coordinates (after the unit conversion), which no format can carry.
void save_mesh(const TriangleMesh& mesh, const std::filesystem::path& path,
               LengthUnit unit = LengthUnit::kMetre);

/// Extensions load_mesh reads, lower case without dot.
std::vector<std::string> supported_mesh_extensions();

}  // namespace pickplan::geometry
