#!/usr/bin/env bash
# Throughput of `pickplan db build` with 1, 2 and 4 shard workers on this machine, and the
# check that every sharded build, merged, equals the one-worker build.
#
#   bench/bench_db_build.sh PICKPLAN SHARED_DATA [PLANNER] [N]
#
# The manifest: every mesh of SHARED_DATA/objects (CGAL parts, the bunny, 3DBenchy, YCB) and
# the shipped bracket, each at three scales (the unit auto picks and the other two of m, cm, mm; 3MF, which declares its unit, once): 55 objects. Prints
# objects/minute per worker count and the speed-up over one worker (the baseline, run in the
# same invocation).
set -euo pipefail
PICKPLAN=$(realpath "$1")
DATA=$(realpath "$2")
PLANNER=${3:-antipodal}
N=${4:-50}
SRC=$(cd "$(dirname "$0")/.." && pwd)
PY=/usr/bin/python3
T=$(mktemp -d /tmp/pickplan-bench-db.XXXXXX)
trap '[ "${KEEP:-}" = 1 ] || rm -rf "$T"' EXIT

M=$T/manifest.txt
{
  echo "# bench_db_build: shared meshes at three scales"
  for f in "$DATA"/objects/cgal/*.off "$DATA"/objects/bunny/bunny.obj \
           "$DATA"/objects/benchy/3DBenchy.3mf "$DATA"/objects/ycb/*/textured_simple_reoriented.obj \
           "$SRC"/data/objects/bracket.stl; do
    case $f in
      */ycb/*) name=$(basename "$(dirname "$f")") ;;
      *) name=$(basename "${f%.*}") ;;
    esac
    # Three scales: the unit auto picks and the two others of m, cm, mm (an entry whose unit
    # equals auto's would be the same mesh: one object under two names). 3MF declares its
    # unit, which --unit does not override: one scale.
    auto_unit=$("$PICKPLAN" mesh info "$f" --json | $PY -c 'import json,sys; print(json.load(sys.stdin)["unit"])')
    units="auto"
    case $f in
      *.3mf) ;;
      *) for u in m cm mm; do [ "$u" = "$auto_unit" ] || units="$units $u"; done ;;
    esac
    for unit in $units; do echo "\"$f\" $unit $name-$unit"; done
  done
} > "$M"
objects=$(grep -vc '^#' "$M")
ARGS=(--manifest "$M" --hand franka_hand --planner "$PLANNER" --n "$N" --max-candidates 4000 --seed 1)

canonical() {  # grasps list by object without ids
  "$PICKPLAN" grasps list --db "$1" --json | $PY -c '
import json, sys
by = {}
for g in json.load(sys.stdin)["grasps"]:
    g.pop("id"); g.pop("run")
    by.setdefault(g["object"], []).append(g)
print(json.dumps(by, sort_keys=True))'
}

echo "db build: $objects objects, planner $PLANNER, --n $N --max-candidates 4000, $(nproc) cores"
printf "%-8s %10s %14s %10s %s\n" workers wall_s objects/min speedup merged_equals_one_worker
base=""
for w in 1 2 4; do
  rm -f "$T"/s*.db "$T"/merged.db
  t0=$(date +%s.%N)
  for ((i = 0; i < w; i++)); do
    "$PICKPLAN" db build "${ARGS[@]}" --db "$T/s$i.db" --shard "$i/$w" > "$T/out$i.txt" 2>&1 &
  done
  status=0
  for ((i = 0; i < w; i++)); do wait -n || status=$?; done
  t1=$(date +%s.%N)
  [ "$status" -le 1 ] || { cat "$T"/out*.txt; exit 1; }
  inputs=()
  for ((i = 0; i < w; i++)); do inputs+=("$T/s$i.db"); done
  m0=$(date +%s.%N)
  "$PICKPLAN" db merge "${inputs[@]}" -o "$T/merged.db" > /dev/null
  m1=$(date +%s.%N)
  canonical "$T/merged.db" > "$T/w$w.json"
  wall=$($PY -c "print(f'{$t1 - $t0:.2f}')")
  [ -n "$base" ] || base=$wall
  same=$([ "$w" = 1 ] || cmp -s "$T/w1.json" "$T/w$w.json" && echo yes || echo NO)
  $PY -c "print(f'{$w:<8} {$wall:>10.2f} {$objects * 60 / $wall:>14.1f} {$base / $wall:>10.2f} $same')"
done
grasps=$($PY -c 'import json,sys; print(sum(len(v) for v in json.load(open(sys.argv[1])).values()))' "$T/w1.json")
$PY -c "print(f'grasps stored: $grasps; merging the 4 shards: {$m1 - $m0:.3f} s ({$grasps / ($m1 - $m0):.0f} grasps/s, process start included)')"

# The same builds with every worker writing one PostgreSQL database at once (a server of its
# own on loopback, started here; skipped when PostgreSQL is not installed). The baseline is
# the one-worker SQLite build above.
PGBIN=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)
if [ -z "$PGBIN" ] || [ ! -x "$PGBIN/initdb" ]; then
  echo "PostgreSQL: not installed, skipped"
  exit 0
fi
AS=()
if [ "$(id -u)" = 0 ]; then AS=(runuser -u postgres --); chown postgres "$T"; fi
PORT=$($PY -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"${AS[@]}" "$PGBIN/initdb" -D "$T/pg" -U pickplan --auth=trust -E UTF8 --no-sync --no-instructions > /dev/null
"${AS[@]}" "$PGBIN/pg_ctl" -D "$T/pg" -l "$T/pg.log" -w -o "-c listen_addresses=127.0.0.1 -p $PORT -k $T" start > /dev/null
trap '"${AS[@]}" "$PGBIN/pg_ctl" -D "$T/pg" -m immediate -w stop > /dev/null; [ "${KEEP:-}" = 1 ] || rm -rf "$T"' EXIT
echo "PostgreSQL $("$PGBIN/postgres" --version | awk '{print $3}') on loopback, every worker writing one database (server fsync on; the CLI commits with synchronous_commit off)"
printf "%-8s %10s %14s %14s %s\n" workers wall_s objects/min vs_sqlite_1 equals_one_worker
for w in 1 2 4; do
  "$PGBIN/createdb" -h 127.0.0.1 -p "$PORT" -U pickplan "b$w"
  URL="postgresql://pickplan@127.0.0.1:$PORT/b$w"
  t0=$(date +%s.%N)
  for ((i = 0; i < w; i++)); do
    "$PICKPLAN" db build "${ARGS[@]}" --db "$URL" --shard "$i/$w" > "$T/pg$i.txt" 2>&1 &
  done
  status=0
  for ((i = 0; i < w; i++)); do wait -n || status=$?; done
  t1=$(date +%s.%N)
  [ "$status" -le 1 ] || { cat "$T"/pg*.txt; exit 1; }
  canonical "$URL" > "$T/pg_w$w.json"
  wall=$($PY -c "print(f'{$t1 - $t0:.2f}')")
  same=$(cmp -s "$T/w1.json" "$T/pg_w$w.json" && echo yes || echo NO)
  $PY -c "print(f'{$w:<8} {$wall:>10.2f} {$objects * 60 / $wall:>14.1f} {$base / $wall:>14.2f} $same')"
done
