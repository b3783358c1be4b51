#pragma once
// Internal: raw readers produce a RawMesh in file units; mesh_io.cpp merges identical
// points, applies units and builds the TriangleMesh.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry::detail {

struct RawMesh {
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
  std::string format;
  bool indexed = true;  ///< false for triangle soups (every corner its own vertex)
  /// Metres per coordinate unit as the file declares it (3MF `unit`, COLLADA `<unit meter>`,
  /// glTF by specification); 0 when the file declares none. Coordinates are in file units.
  double unit_metres = 0;
  /// How the file declares its unit, for messages (`3MF unit="centimeter"`); set with a
  /// zero unit_metres when the declared value is not a valid unit.
  std::string unit_declared;
  std::size_t ignored_primitives = 0;
  std::vector<std::string> warnings;  ///< without the file-name prefix
};

/// The message of a load that ran out of its budget.
std::string over_budget_message(std::string_view name, double budget_s);

/// How long a read may take. `budget_s`: the file's own load budget (≤ 0: none); running out
/// of it blames the file (InputError). `deadline`: the caller's (a whole command's); running
/// out of it throws BudgetExceeded. `progress`: called about every 0.25 s with the seconds
/// since the read began (empty: not called).
struct LoadLimits {
  double budget_s = 0;
  Deadline deadline;
  std::function<void(double)> progress;
};

/// A reader's limits, checked every 65536 records (check() at other points).
class LoadBudget {
 public:
  LoadBudget(std::string_view name, const LoadLimits& limits)
      : name_(name), limits_(limits), own_(limits.budget_s) {}
  void tick() {
    if ((++records_ & 0xffff) == 0) check();
  }
  /// Throws when a limit has run out; reports progress when due.
  void check();
  [[noreturn]] void over() const;

 private:
  std::string_view name_;
  const LoadLimits& limits_;
  Deadline own_;
  double next_progress_s_ = 0.25;
  std::uint64_t records_ = 0;
};

/// Throws BudgetExceeded for a read of `name` stopped by the caller's deadline `elapsed_s`
/// into reading (< 0: before it began).
[[noreturn]] void caller_budget_ran_out(std::string_view name, double elapsed_s);

/// STL (binary or ASCII). `name` prefixes error messages. Throws InputError, also when
/// reading takes longer than the file's budget; BudgetExceeded past the caller's deadline.
RawMesh read_stl(std::span<const std::uint8_t> bytes, std::string_view name,
                 const LoadLimits& limits = {});

/// OFF (Geomview: OFF, COFF, NOFF, CNOFF, STOFF, 4OFF headers; ASCII). Throws InputError
/// naming the line on malformed records, out-of-range indices or a count mismatch, and when
/// reading takes longer than the file's budget; BudgetExceeded past the caller's deadline.
RawMesh read_off(std::span<const std::uint8_t> bytes, std::string_view name,
                 const LoadLimits& limits = {});

/// What assimp does not tell or check, read from the file itself before the import: the
/// unit it declares (3MF, COLLADA, glTF: stored in `raw`), and face indices beyond 32 bits or
/// beyond the vertex count (ASCII PLY, COLLADA `<p>`; 3MF: the whole model through
/// read_3mf), which assimp would wrap silently. Throws InputError naming the face and the
/// index.
void probe_file(std::span<const std::uint8_t> bytes, std::string_view ext, std::string_view name,
                RawMesh& raw);

/// The entry `entry` (matched without regard to case, as OPC part names are) of a zip
/// archive, inflated, at most `max_bytes` of it (the rest is cut off). std::nullopt when the
/// archive or the entry cannot be read (also a compression other than stored or deflate).
std::optional<std::string> read_zip_entry(std::span<const std::uint8_t> zip, std::string_view entry,
                                          std::size_t max_bytes);

/// The entry `entry` of a zip archive (matched as read_zip_entry matches it), inflated as
/// it is read, so that a reader can parse it in pieces.
class ZipEntryStream {
 public:
  ZipEntryStream(std::span<const std::uint8_t> zip, std::string_view entry);
  ~ZipEntryStream();
  ZipEntryStream(const ZipEntryStream&) = delete;
  ZipEntryStream& operator=(const ZipEntryStream&) = delete;
  /// False when the archive or the entry cannot be read (also zip64, or a compression other
  /// than stored or deflate).
  bool ok() const { return impl_ != nullptr; }
  /// The inflated size the archive's directory declares for the entry.
  std::uint32_t declared_size() const;
  /// Up to `n` more bytes of the entry into `out`; fewer only at its end (0 past it).
  /// std::nullopt where the data is damaged or cut short.
  std::optional<std::size_t> read(char* out, std::size_t n);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One entry of a zip archive's central directory, as it declares itself.
struct ZipEntryInfo {
  std::string name;
  std::uint32_t inflated_size = 0;  ///< 0xFFFFFFFF: a zip64 entry
  std::uint32_t method = 0;         ///< 0 stored, 8 deflate
};
/// The entries of a zip archive's central directory; std::nullopt when it cannot be read
/// (not a zip archive, or a damaged one).
std::optional<std::vector<ZipEntryInfo>> list_zip(std::span<const std::uint8_t> zip);

/// 3MF (pickplan's own reader): the package's root model part (found through _rels/.rels),
/// its `<build>` items, each item's object (a `<mesh>`, or `<components>` of other objects,
/// nested) placed by the item's and the components' transforms, and the `unit` of `<model>`
/// (stored in the RawMesh; coordinates stay in file units). Objects in other model parts
/// that components or items name with the production extension's `p:path` are read too.
/// Throws InputError naming the part, the line and the problem (out-of-range or malformed
/// indices, malformed numbers or transforms, undefined objects, component cycles, a build
/// without items, a package over kMaxInputFileBytes of inflated content), also when reading
/// takes longer than the file's budget; BudgetExceeded past the caller's deadline.
RawMesh read_3mf(std::span<const std::uint8_t> bytes, std::string_view name,
                 const LoadLimits& limits = {});

/// Any assimp format. Reads from `path` when non-empty (so side files resolve), else from
/// `bytes` with `ext` as the format hint. The import runs in a forked child process so that
/// an assimp crash or hang (seen on malformed files) becomes an InputError; the child is
/// killed when either limit runs out (InputError for the file's budget, BudgetExceeded for the
/// caller's deadline). Throws InputError.
RawMesh read_with_assimp(const std::string& path, std::span<const std::uint8_t> bytes,
                         std::string_view ext, std::string_view name, const LoadLimits& limits);
bool assimp_supports(std::string_view ext);

void write_stl(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);
void write_obj(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);
void write_ply(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);
void write_off(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);

}  // namespace pickplan::geometry::detail
