#!/usr/bin/env bash
# A real single-node Slurm cluster (munged, slurmctld, slurmd on this machine, in a temporary
# folder, stopped afterwards) runs `pickplan db build` as an array job of 4 tasks over a
# manifest; the merged shards must equal a one-process build of the same manifest.
#
#   slurm_array_test.sh PICKPLAN SOURCE_DIR
#
# Exit 0 pass, 1 fail, 77 skip (Slurm or munge not installed; a failure under CI=true).
set -euo pipefail
PICKPLAN=$1
SRC=$2
PY=/usr/bin/python3

missing=()
for tool in munged slurmctld slurmd sbatch sinfo scontrol; do
  command -v "$tool" >/dev/null 2>&1 || [ -x "/usr/sbin/$tool" ] || missing+=("$tool")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "Slurm/munge not installed (missing: ${missing[*]}); scripts/install-deps installs them"
  if [ "${CI:-}" = "true" ]; then exit 1; fi
  exit 77
fi
PATH=$PATH:/usr/sbin

T=$(mktemp -d /tmp/pickplan-slurm.XXXXXX)
chmod 700 "$T"
cleanup() {
  for p in slurmd slurmctld munged; do
    if [ -f "$T/$p.pid" ]; then kill "$(cat "$T/$p.pid")" 2>/dev/null || true; fi
  done
  sleep 0.5
  for p in slurmd slurmctld munged; do
    if [ -f "$T/$p.pid" ]; then kill -9 "$(cat "$T/$p.pid")" 2>/dev/null || true; fi
  done
  if [ "${KEEP:-}" != "1" ]; then rm -rf "$T"; fi
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$T"/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -20 "$f"; }; done
  exit 1
}

# munge: its own key, socket and files in $T.
mkdir -p "$T/munge"
chmod 700 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.socket" \
  --pid-file="$T/munged.pid" --log-file="$T/munged.log" --seed-file="$T/munge/seed" \
  || fail "munged did not start"

# Free TCP ports for slurmctld and slurmd on loopback.
read -r CTLD_PORT SLURMD_PORT < <($PY -c '
import socket
s=[socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
HOST=$(hostname -s)
CPUS=$(nproc)
mkdir -p "$T/state" "$T/spool"
cat > "$T/slurm.conf" <<CONF
ClusterName=pickplan-test
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=test Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$T/slurm.conf
slurmctld -i -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
ready=""
for _ in $(seq 1 150); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null || true)
  if [ "$state" = "idle" ]; then ready=1; break; fi
  sleep 0.2
done
[ -n "$ready" ] || fail "the node did not become idle (sinfo: ${state:-nothing})"

# The manifest: the shipped bracket at two scales and generated shapes.
W=$T/work
mkdir -p "$W"
cp "$SRC/data/objects/bracket.stl" "$W/"
"$PICKPLAN" mesh generate box "$W/box.stl" --size-x 0.04 --size-y 0.03 --size-z 0.05 >/dev/null
"$PICKPLAN" mesh generate cylinder "$W/can.stl" --radius 0.03 --height 0.1 >/dev/null
"$PICKPLAN" mesh generate sphere "$W/ball.stl" --radius 0.025 >/dev/null
"$PICKPLAN" mesh generate torus "$W/ring.stl" --radius 0.03 --minor 0.012 >/dev/null
cat > "$W/parts.txt" <<MANIFEST
bracket.stl mm
bracket.stl cm bracket_cm
box.stl
can.stl
ball.stl
ring.stl
box.stl cm box_cm
can.stl mm can_mm
MANIFEST
ARGS="--manifest $W/parts.txt --hand franka_hand --planner antipodal --n 10 --seed 3"

cat > "$W/job.sh" <<JOB
#!/usr/bin/env bash
exec "$PICKPLAN" db build $ARGS --db "$W/shard_\$SLURM_ARRAY_TASK_ID.db" --json
JOB
chmod +x "$W/job.sh"
sbatch --wait --array=0-3 --cpus-per-task=1 --output="$W/task_%a.out" --error="$W/task_%a.err" \
  --chdir="$W" "$W/job.sh" > "$W/sbatch.out" 2>&1 || {
  cat "$W/sbatch.out"
  for f in "$W"/task_*.err; do [ -f "$f" ] && { echo "--- $f"; cat "$f"; }; done
  fail "the array job failed"
}
for i in 0 1 2 3; do
  shard=$($PY -c 'import json,sys; print(json.load(open(sys.argv[1]))["shard"])' "$W/task_$i.out") ||
    fail "task $i printed no JSON: $(cat "$W/task_$i.out" "$W/task_$i.err")"
  [ "$shard" = "$i/4" ] || fail "task $i ran shard $shard"
done
"$PICKPLAN" db merge "$W"/shard_{0,1,2,3}.db -o "$W/merged.db" >/dev/null || fail "merge failed"
"$PICKPLAN" db build $ARGS --db "$W/one.db" >/dev/null || fail "the one-process build failed"
for db in merged one; do
  "$PICKPLAN" grasps list --db "$W/$db.db" --json | $PY -c '
import json, sys
j = json.load(sys.stdin)
by = {}
for g in j["grasps"]:
    g.pop("id"); g.pop("run")
    by.setdefault(g["object"], []).append(g)
print(json.dumps(by, sort_keys=True))' > "$W/$db.json"
done
cmp -s "$W/merged.json" "$W/one.json" || fail "the merged shards differ from the one-process build"
objects=$($PY -c 'import json,sys; print(len(json.load(open(sys.argv[1]))))' "$W/one.json")
[ "$objects" = 8 ] || fail "expected 8 objects, got $objects"
echo "PASS: Slurm array of 4 tasks on $HOST, merged equals one process ($objects objects)"
