// The database file under stress: a writer killed mid-run, corrupt, truncated and foreign
// files, newer schemas, and the migration framework.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <set>

#include "db_support.hpp"
#include "pickplan/db/detail/sqlite.hpp"
#include "test_support.hpp"

namespace pickplan::db {
namespace {

namespace fs = std::filesystem;
using pickplan::testing::ScopedTempDir;
using namespace pickplan::db::testing;

std::vector<grasp::Grasp> seeded_grasps(int n) {
  Rng rng(2024);
  std::vector<grasp::Grasp> gs;
  for (int i = 0; i < n; ++i) gs.push_back(random_grasp(rng, i));
  return gs;
}

// Child: opens the db, starts the run, adds grasps one transaction each and reports every
// committed id through the pipe. Never returns.
[[noreturn]] void writer_child(const fs::path& p, int fd, int n) {
  try {
    auto db = GraspDatabase::open(p, OpenMode::kCreate);
    const auto oid = db.upsert_object(box_object());
    const auto hid = db.upsert_hand(test_hand());
    const auto run = db.begin_run({oid, hid, "surface-normal", "{}", 3}).run.id;
    Rng rng(2024);  // the sequence of seeded_grasps(), generated as it goes
    for (int i = 0; i < n; ++i) {
      const auto g = random_grasp(rng, i);
      const std::int64_t id = db.add_grasp(run, g);
      std::int64_t msg[2] = {id, g.candidate_index};
      if (write(fd, msg, sizeof msg) != static_cast<ssize_t>(sizeof msg)) _exit(3);
    }
  } catch (...) {
    _exit(2);
  }
  _exit(0);
}

TEST(GraspDbCrash, KilledWriterLosesNoCommittedGrasp) {
  ScopedTempDir d;
  const auto p = d.path / "crash.db";
  constexpr int kTotal = 200000;  // far more than it can write before the kill
  const auto expected = seeded_grasps(400);
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE(round);
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      close(fds[0]);
      writer_child(p, fds[1], kTotal);
    }
    close(fds[1]);
    // Let it commit a number of grasps (more in later rounds: resumed runs skip nothing but
    // re-add the stored ones idempotently), then kill -9 mid-run.
    const int wait_for = 20 + 30 * round;
    std::map<std::int64_t, std::int64_t> committed;  // id -> candidate index
    std::int64_t msg[2];
    while (static_cast<int>(committed.size()) < wait_for &&
           read(fds[0], msg, sizeof msg) == static_cast<ssize_t>(sizeof msg)) {
      committed[msg[0]] = msg[1];
    }
    ASSERT_EQ(static_cast<int>(committed.size()), wait_for) << "writer died early";
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    close(fds[0]);

    auto db = GraspDatabase::open(p, OpenMode::kReadWrite);
    EXPECT_EQ(db.integrity_check(), "ok");
    const auto runs = db.runs();
    ASSERT_EQ(runs.size(), 1u) << "resumed, not duplicated";
    EXPECT_EQ(runs[0].status, "running");
    EXPECT_EQ(runs[0].attempts, round + 1);
    EXPECT_GE(runs[0].grasp_count, wait_for);
    for (const auto& [id, idx] : committed) {
      const auto g = db.get_grasp(id);
      ASSERT_TRUE(g.has_value()) << "committed grasp " << id << " lost";
      ASSERT_EQ(g->grasp.candidate_index, idx);
      ASSERT_LT(idx, static_cast<std::int64_t>(expected.size()));
      EXPECT_EQ(g->grasp.pose.matrix(), expected[static_cast<std::size_t>(idx)].pose.matrix());
    }
    // Stored grasps are exactly candidates 0..k-1, no duplicates.
    const auto all = db.query_grasps({});
    std::set<int> idx;
    for (const auto& g : all) idx.insert(g.grasp.candidate_index);
    EXPECT_EQ(idx.size(), all.size());
    EXPECT_EQ(*idx.rbegin() + 1, static_cast<int>(all.size()));
  }
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

void expect_rejected_untouched(const fs::path& p, const std::string& must_contain) {
  const FileSnapshot before(p);
  for (const auto mode : {OpenMode::kReadOnly, OpenMode::kReadWrite, OpenMode::kCreate}) {
    try {
      GraspDatabase::open(p, mode);
      ADD_FAILURE() << p << " opened in mode " << static_cast<int>(mode);
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(p.string()), std::string::npos) << what;
      EXPECT_NE(what.find(must_contain), std::string::npos) << what;
    }
  }
  EXPECT_TRUE(FileSnapshot(p) == before) << p << " was modified";
  EXPECT_FALSE(fs::exists(p.string() + "-journal"));
}

TEST(GraspDbFiles, RandomBytesRejectedUntouched) {
  ScopedTempDir d;
  Rng rng(3);
  std::string bytes(8192, '\0');
  for (auto& c : bytes) c = static_cast<char>(rng.uniform_int(256));
  write_bytes(d.path / "random.db", bytes);
  expect_rejected_untouched(d.path / "random.db", "not a grasp database");
  write_bytes(d.path / "tiny.db", "hello");
  expect_rejected_untouched(d.path / "tiny.db", "shorter than a SQLite header");
  // A text file that happens to be named .db.
  write_bytes(d.path / "notes.db", std::string(200, 'x'));
  expect_rejected_untouched(d.path / "notes.db", "no SQLite header");
}

TEST(GraspDbFiles, TruncatedDatabaseRejectedUntouched) {
  ScopedTempDir d;
  const auto p = d.path / "full.db";
  {
    auto db = GraspDatabase::open(p, OpenMode::kCreate);
    const auto run =
        db.begin_run({db.upsert_object(box_object()), db.upsert_hand(test_hand()), "p", "{}", 1})
            .run.id;
    db.add_grasps(run, seeded_grasps(300));
  }  // closing checkpoints the WAL into the file
  ASSERT_FALSE(fs::exists(p.string() + "-wal"));
  const FileSnapshot full(p);
  ASSERT_GT(full.bytes.size(), 40000u);
  const auto half = d.path / "half.db";
  write_bytes(half, full.bytes.substr(0, full.bytes.size() / 2 + 100));
  expect_rejected_untouched(half, "truncated");
  const auto pages = d.path / "pages.db";  // cut at a page boundary
  write_bytes(pages, full.bytes.substr(0, 4096 * 3));
  expect_rejected_untouched(pages, "truncated");
}

TEST(GraspDbFiles, ForeignSqliteFileRejectedUntouched) {
  ScopedTempDir d;
  const auto p = d.path / "shop.db";
  {
    detail::Connection c(p, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    c.exec(
        "CREATE TABLE customers(id INTEGER PRIMARY KEY, name TEXT);"
        "INSERT INTO customers(name) VALUES('ada'), ('alan');"
        "CREATE TABLE orders(id INTEGER PRIMARY KEY, customer INTEGER)");
  }
  expect_rejected_untouched(p, "another application's SQLite database");
  try {
    GraspDatabase::open(p, OpenMode::kReadOnly);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("customers, orders"), std::string::npos) << e.what();
  }
  // One with its own application_id (e.g. a GeoPackage) is rejected from its header alone.
  const auto g = d.path / "map.gpkg";
  {
    detail::Connection c(g, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    c.exec("PRAGMA application_id = 1196444487; CREATE TABLE gpkg_contents(table_name TEXT)");
  }
  expect_rejected_untouched(g, "application_id 0x47504b47");
}

TEST(GraspDbFiles, EmptySqliteFileAdoptedByCreateOnly) {
  ScopedTempDir d;
  const auto p = d.path / "empty.sqlite";
  {
    detail::Connection c(p, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    c.exec("PRAGMA user_version = 3");  // writes a header page, no tables
  }
  ASSERT_GT(fs::file_size(p), 0u);
  const FileSnapshot before(p);
  EXPECT_THROW(GraspDatabase::open(p, OpenMode::kReadOnly), InputError);
  EXPECT_THROW(GraspDatabase::open(p, OpenMode::kReadWrite), InputError);
  EXPECT_TRUE(FileSnapshot(p) == before);
  EXPECT_EQ(GraspDatabase::open(p, OpenMode::kCreate).schema_version(), kSchemaVersion);
}

TEST(GraspDbFiles, NewerSchemaRejectedUntouched) {
  ScopedTempDir d;
  const auto p = d.path / "future.db";
  {
    auto db = GraspDatabase::open(p, OpenMode::kCreate);
    db.upsert_object(box_object());
  }
  {
    detail::Connection c(p, SQLITE_OPEN_READWRITE);
    c.exec("INSERT INTO schema_version VALUES(7, '2030-01-01T00:00:00Z', 'from the future')");
  }
  ASSERT_FALSE(fs::exists(p.string() + "-wal"));
  expect_rejected_untouched(p, "schema version 7, newer than this pickplan knows (1)");
}

TEST(GraspDbMigrations, ToyStepForwardKeepsData) {
  ScopedTempDir d;
  const auto p = d.path / "m.db";
  {
    auto db = GraspDatabase::open(p, OpenMode::kCreate);  // v0 → v1
    const auto run =
        db.begin_run({db.upsert_object(box_object()), db.upsert_hand(test_hand()), "p", "{}", 1})
            .run.id;
    db.add_grasps(run, seeded_grasps(5));
  }
  std::vector<detail::Migration> ms = detail::builtin_migrations();
  ms.push_back({2, "toy: grasp notes", [](detail::Connection& c) {
                  c.exec("ALTER TABLE grasps ADD COLUMN note TEXT NOT NULL DEFAULT ''");
                  c.exec("UPDATE grasps SET note = 'v1 grasp'");
                }});
  {
    // A failing step is rolled back: still version 1, data intact.
    std::vector<detail::Migration> broken = detail::builtin_migrations();
    broken.push_back({2, "broken", [](detail::Connection& c) {
                        c.exec("ALTER TABLE grasps ADD COLUMN x TEXT");
                        c.exec("THIS IS NOT SQL");
                      }});
    detail::Connection c(p, SQLITE_OPEN_READWRITE);
    EXPECT_THROW(detail::migrate(c, broken), Error);
    EXPECT_EQ(detail::read_schema_version(c), 1);
    EXPECT_THROW(detail::Statement(c, "SELECT x FROM grasps"), Error);
    // The good step.
    EXPECT_EQ(detail::migrate(c, ms), 2);
    EXPECT_EQ(detail::migrate(c, ms), 2) << "idempotent";
    detail::Statement s(c, "SELECT COUNT(*), MIN(note) FROM grasps");
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.int64(0), 5);
    EXPECT_EQ(s.text(1), "v1 grasp");
    detail::Statement v(c, "SELECT version, description FROM schema_version ORDER BY version");
    ASSERT_TRUE(v.step());
    EXPECT_EQ(v.int64(0), 1);
    ASSERT_TRUE(v.step());
    EXPECT_EQ(v.int64(0), 2);
    EXPECT_EQ(v.text(1), "toy: grasp notes");
    // A migration list that skips a version is a programming error.
    std::vector<detail::Migration> gap = ms;
    gap.push_back({4, "gap", [](detail::Connection&) {}});
    EXPECT_THROW(detail::migrate(c, gap), Error);
    EXPECT_EQ(detail::read_schema_version(c), 2);
  }
  // This build knows only version 1: the migrated file is "newer".
  EXPECT_THROW(GraspDatabase::open(p, OpenMode::kReadOnly), InputError);
}

TEST(GraspDbFiles, DamagedPageIsAnInputError) {
  ScopedTempDir d;
  const auto p = d.path / "dmg.db";
  {
    auto db = GraspDatabase::open(p, OpenMode::kCreate);
    const auto run =
        db.begin_run({db.upsert_object(box_object()), db.upsert_hand(test_hand()), "p", "{}", 1})
            .run.id;
    db.add_grasps(run, seeded_grasps(400));
  }
  FileSnapshot s(p);
  // Overwrite every page from the 4th on (the grasps table's b-tree) with garbage, keeping the
  // size: the header check passes, reading the grasps must fail cleanly.
  Rng rng(11);
  for (std::size_t i = 3 * 4096; i < s.bytes.size(); ++i) {
    s.bytes[i] = static_cast<char>(rng.uniform_int(256));
  }
  write_bytes(p, s.bytes);
  try {
    auto db = GraspDatabase::open(p, OpenMode::kReadOnly);
    (void)db.query_grasps({});
    const std::string ic = db.integrity_check();
    EXPECT_NE(ic, "ok");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pickplan::db
