#!/usr/bin/env bash
# make test-cluster: a one-node Slurm cluster on this machine (Debian's slurm-wlm and munge: a
# munged, a slurmctld and a slurmd on localhost, with a config written here), a job array of
# examples/slurm/batch.sbatch over ../shared/mocap's clips plus generated ones, merged, and
# compared with a one-machine run of the same batch: the same records and the same outputs, byte
# for byte. The daemons are stopped at the end, whatever happens.
#   tests/cluster/run.sh KEYFIT
set -uo pipefail
cd "$(dirname "$0")/../.."
KEYFIT=$(realpath "$1")
W=$(realpath -m "${2:-build/cluster}")
M=../shared/mocap
rm -rf "$W"
mkdir -p "$W/spool" "$W/state" "$W/munge" "$W/logs"
chmod 711 "$W/munge"
pids=()
stop() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
}
trap stop EXIT

# munge: a key of its own, a socket of its own.
dd if=/dev/urandom of="$W/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$W/munge/munge.key"
munged --force --foreground --key-file="$W/munge/munge.key" --socket="$W/munge/socket" \
  --pid-file="$W/munge/pid" --seed-file="$W/munge/seed" >"$W/logs/munged.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$W/munge/socket" ] && break; sleep 0.1; done

host=$(hostname -s)
cpus=$(nproc)
cat >"$W/slurm.conf" <<CONF
ClusterName=keyfit
SlurmctldHost=$host
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$W/munge/socket
CredType=cred/munge
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/logs/slurmctld.log
SlurmdLogFile=$W/logs/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=keyfit Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$W/slurm.conf"
slurmctld -D -i >"$W/logs/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D >"$W/logs/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 100); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE 'idle|mixed'; then up=1; break; fi
  sleep 0.2
done
if [ $up -ne 1 ]; then
  echo "FAIL the one-node cluster did not come up"
  tail -20 "$W"/logs/*
  exit 1
fi
echo "ok   a one-node Slurm cluster: $(sinfo -h -o '%P %D node, %c CPUs, %T')"

# The dataset: the shared clips and generated ones (the walk at other names and depths).
D="$W/data"
mkdir -p "$D/generated/a" "$D/generated/b/c"
if [ -d "$M" ]; then cp -r "$M"/*.bvh "$M/other" "$D/"; fi
for i in $(seq 1 12); do cp testdata/walk.bvh "$D/generated/a/walk$i.bvh"; done
for i in 1 2 3; do cp testdata/walk.bvh "$D/generated/b/c/walk$i.bvh"; done
cp testdata/csv/nonuniform.csv "$D/generated/b/"
clips=$(find "$D" -type f ! -name '*.asf' | wc -l)

failed=0
# A job array of 4 tasks over the dataset, waited for.
job=$(KEYFIT=$KEYFIT sbatch --parsable --wait --array=0-3 --output="$W/logs/task-%a.log" \
  --chdir="$W" examples/slurm/batch.sbatch "$D" "$W/cluster")
code=$?
echo "     sbatch job $job ended with exit $code"
"$KEYFIT" batch --merge "$W/cluster" -q
merged=$?
tasks=$(ls "$W/cluster"/manifest.*.jsonl 2>/dev/null | wc -l)
if [ "$tasks" -eq 4 ]; then echo "ok   4 array tasks wrote 4 shard manifests"; else
  echo "FAIL $tasks shard manifests"; tail -5 "$W"/logs/task-*.log; failed=1
fi

# The same batch on one machine, no scheduler.
"$KEYFIT" batch "$D" -o "$W/one" -q
one=$?
records() {
  python3 -c '
import json, sys
for line in open(sys.argv[1]):
    r = json.loads(line)
    r.pop("seconds"); r.pop("root")
    print(json.dumps(r, sort_keys=True))' "$1" | sort
}
outputs() { (cd "$1" && find . \( -name '*.keys.json' -o -name '*.glb' \) -print0 | sort -z | xargs -0 sha256sum); }
if [ "$merged" -eq "$one" ] && [ "$(wc -l <"$W/cluster/manifest.jsonl")" -eq "$clips" ] &&
  cmp -s <(records "$W/cluster/manifest.jsonl") <(records "$W/one/manifest.jsonl"); then
  echo "ok   the merged manifest of the array is the one-machine run's ($clips clips, exit $one)"
else
  echo "FAIL the merged manifest differs from the one-machine run's (exit $merged against $one)"
  diff <(records "$W/cluster/manifest.jsonl") <(records "$W/one/manifest.jsonl") | head -5
  failed=1
fi
if cmp -s <(outputs "$W/cluster") <(outputs "$W/one"); then
  echo "ok   the array's outputs are the one-machine run's, byte for byte ($(outputs "$W/one" | wc -l) files)"
else
  echo "FAIL the outputs differ"
  failed=1
fi
scontrol shutdown >/dev/null 2>&1
exit $failed
