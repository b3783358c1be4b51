#pragma once
// Output files of the exports: never the input database, written whole or not at all.
#include <filesystem>
#include <string>

namespace pickplan::db::detail {

/// Throws InputError when `out` is the database `db_path` (the same file by any path, symlink
/// or hard link) or one of SQLite's files beside it (-wal, -shm, -journal, also by name when
/// they do not exist right now). `what` names the output in the message (e.g. "--out x.json").
void refuse_output_over_input(const std::string& out, const std::filesystem::path& db_path,
                              const std::string& what);

/// Writes `text` to a new temporary file beside `out` and renames it over `out`: a reader sees
/// the old file or the new one, never half of one. InputError when it cannot.
void write_file_atomically(const std::string& out, const std::string& text);

}  // namespace pickplan::db::detail
