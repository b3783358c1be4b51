#include "pickplan/db/detail/output_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "pickplan/core/error.hpp"

namespace pickplan::db::detail {

namespace fs = std::filesystem;

void refuse_output_over_input(const std::string& out, const fs::path& db_path,
                              const std::string& what) {
  std::error_code ec;
  const auto same = [&](const fs::path& a, const fs::path& b) {
    std::error_code e;
    return fs::exists(a, e) && fs::exists(b, e) && fs::equivalent(a, b, e);
  };
  if (same(out, db_path)) {
    throw InputError(what + " is the database being exported (" + db_path.string() +
                     "); nothing was written — give another output file");
  }
  // Also by name, for sidecars that do not exist right now (-wal/-shm come and go).
  const fs::path out_abs = fs::weakly_canonical(fs::absolute(out, ec), ec);
  const fs::path db_abs = fs::weakly_canonical(fs::absolute(db_path, ec), ec);
  for (const char* suffix : {"-wal", "-shm", "-journal"}) {
    const fs::path side = db_path.string() + suffix;
    if (same(out, side) || (!out_abs.empty() && out_abs == fs::path(db_abs.string() + suffix))) {
      throw InputError(what + " is SQLite's " + (suffix + 1) + " file of the database " +
                       db_path.string() + "; nothing was written — give another output file");
    }
  }
}

void write_file_atomically(const std::string& out, const std::string& text) {
  std::string tmpl = out + ".XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    throw InputError(out + ": cannot write here (" + std::strerror(errno) +
                     "); check the folder and its permissions");
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmpl.c_str());
      throw InputError(out + ": write failed (" + std::strerror(err) + "; disk full?)");
    }
    done += static_cast<std::size_t>(n);
  }
  const mode_t mask = ::umask(0);  // mkstemp creates 0600; give the file the usual mode
  ::umask(mask);
  (void)::fchmod(fd, 0666 & ~mask);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmpl.c_str());
    throw InputError(out + ": write failed (" + std::strerror(err) + ")");
  }
  std::error_code ec;
  fs::rename(tmpl, out, ec);
  if (ec) {
    fs::remove(tmpl, ec);
    throw InputError(out + ": cannot replace the file (" + ec.message() + ")");
  }
}

}  // namespace pickplan::db::detail
