#!/usr/bin/env bash
# run_slurm_array_test.sh DQPOSE SOURCE_DIR: starts a single-node Slurm cluster on this machine
# (munged, slurmctld, slurmd; every config, key, socket, state, log and pid file in a temporary
# folder, the daemons on free ports of 127.0.0.1), submits a sequence as an array of 3 frame
# ranges with tools/slurm/render_array.sh, waits for it, and checks that the frames are byte for
# byte those of one `dqpose render` run. Every daemon it started is stopped on any exit (trap),
# and each runs under `timeout` so that none outlives a killed test by more than 5 minutes.
# Exit 77 (skipped) where Slurm cannot start here: not installed, not root, no munge key.
set -euo pipefail
dqpose="$1" source_dir="$2"
data="$source_dir/tests/data"
source "$(dirname "${BASH_SOURCE[0]}")/test_sequence.sh"
skip() { echo "skipped: $*"; exit 77; }
fail() { echo "FAILED: $*"; exit 1; }

for tool in munged mungekey munge unmunge slurmctld slurmd sbatch squeue scontrol scancel sinfo python3 timeout; do
  command -v "$tool" >/dev/null ||
    skip "'$tool' is not installed (Debian: munge slurmctld slurmd slurm-client, as in tools/dev.sh PACKAGES)"
done
[ "$(id -u)" -eq 0 ] || skip "slurmd must run as root to start jobs (this is uid $(id -u))"

tmp="$(mktemp -d "${TMPDIR:-/tmp}/dqpose-slurm.XXXXXX")"
chmod 755 "$tmp"  # munged wants its socket's folders open to all (the key's folder stays 0700)
conf="$tmp/slurm.conf"
daemons=()  # pids of the daemons started here (stopped in reverse order)
job_id=""

# Slurm commands of this cluster only: the configuration is given to each, never exported.
slurm() { SLURM_CONF="$conf" "$@"; }

# The processes of this cluster (daemons, step daemons, job tasks): their environment holds
# SLURM_CONF=$conf. Read with bash builtins alone: no process is started per /proc entry.
cluster_pids() {
  local entry vars IFS=$'\n'
  for entry in /proc/[0-9]*; do
    { mapfile -d '' -t vars <"$entry/environ"; } 2>/dev/null || continue
    [[ $'\n'"${vars[*]}"$'\n' == *$'\n'"SLURM_CONF=$conf"$'\n'* ]] && printf '%s\n' "${entry#/proc/}"
  done
  return 0
}

dump_logs() {
  local f
  for f in "$tmp"/log/*.log "$tmp"/array/slurm-*.out; do
    [ -f "$f" ] || continue
    echo "---- $f (last 30 lines)"
    tail -n 30 "$f"
  done
}

# running PID: the process exists and has not exited (a child that exited is a zombie until
# it is waited for, and `kill -0` still reaches a zombie).
running() {
  local stat
  { read -r stat <"/proc/$1/stat"; } 2>/dev/null || return 1
  stat="${stat##*) }"
  [ "${stat%% *}" != Z ]
}

cleanup() {
  local status=$? pid i t comm step_daemons leftovers
  set +e
  trap - EXIT HUP INT PIPE TERM
  # A job still queued or running is cancelled while the controller is up to do it.
  if [ -n "$job_id" ] && [ -n "$(slurm squeue -h -j "$job_id" 2>/dev/null)" ]; then
    slurm scancel "$job_id"
    for ((i = 0; i < 100; ++i)); do [ -z "$(slurm squeue -h -j "$job_id" 2>/dev/null)" ] && break; sleep 0.1; done
  fi
  # Step daemons (parents of the job tasks) report to slurmd for a moment after their task
  # ends: let them finish before slurmd stops.
  for ((i = 0; i < 50; ++i)); do
    step_daemons=""
    for pid in $(cluster_pids); do
      { read -r comm <"/proc/$pid/comm"; } 2>/dev/null && [ "$comm" = slurmstepd ] && step_daemons+="$pid "
    done
    [ -z "$step_daemons" ] && break
    sleep 0.2
  done
  for ((i = ${#daemons[@]} - 1; i >= 0; --i)); do
    pid="${daemons[i]}"
    kill -TERM "$pid" 2>/dev/null
    for ((t = 0; t < 100; ++t)); do running "$pid" || break; sleep 0.05; done
    if running "$pid"; then
      kill -KILL "$pid"
      echo "FAILED: daemon $pid did not stop on SIGTERM (killed)"
      status=1
    fi
    wait "$pid" 2>/dev/null
  done
  leftovers="$(cluster_pids | tr '\n' ' ')"
  if [ -n "$leftovers" ]; then
    echo "FAILED: processes of the test cluster still running after it stopped: $leftovers(killed)"
    kill -KILL $leftovers 2>/dev/null
    status=1
  fi
  [ "$status" -eq 0 ] || dump_logs
  rm -rf "$tmp"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 129' HUP
trap 'exit 130' INT
trap 'exit 141' PIPE
trap 'exit 143' TERM

# wait_for SECONDS WHAT COMMAND...: polls COMMAND every 0.1 s until it succeeds (or fails the test).
wait_for() {
  local seconds="$1" what="$2" i
  shift 2
  for ((i = 0; i < seconds * 10; ++i)); do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.1
  done
  fail "$what within $seconds s"
}

# Every daemon started here still runs.
daemons_alive() { local pid; for pid in "${daemons[@]}"; do running "$pid" || return 1; done; }

# start_daemon LOG COMMAND...: COMMAND (in the foreground mode of the daemon) in the background,
# capped at 5 minutes; `timeout` passes our SIGTERM on to it.
start_daemon() {
  local log="$1"
  shift
  SLURM_CONF="$conf" timeout -k 5 300 "$@" >"$log" 2>&1 &
  daemons+=($!)
}

mkdir -p "$tmp"/{munge,log,ctld,slurmd,array,single}
chmod 700 "$tmp/munge"

# munge: a fresh key of our own, its socket in the temporary folder.
mungekey --create --keyfile="$tmp/munge/munge.key" >"$tmp/log/mungekey.log" 2>&1 ||
  skip "mungekey cannot create a key in $tmp/munge: $(cat "$tmp/log/mungekey.log")"
start_daemon "$tmp/log/munged.log" munged -F --key-file="$tmp/munge/munge.key" --socket="$tmp/munge.socket" \
  --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/munged.seed"
munge_works() { munge -S "$tmp/munge.socket" -n | unmunge -S "$tmp/munge.socket"; }
for ((i = 0; i < 50; ++i)); do munge_works >/dev/null 2>&1 && break; daemons_alive || break; sleep 0.1; done
munge_works >/dev/null 2>&1 || skip "munged does not start here: $(tail -n 3 "$tmp/log/munged.log")"

# Two free TCP ports on 127.0.0.1 for slurmctld and slurmd.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
a, b = socket.socket(), socket.socket()
a.bind(("127.0.0.1", 0)); b.bind(("127.0.0.1", 0))
print(a.getsockname()[1], b.getsockname()[1])')
# This machine as slurmd sees it (NodeName=HOST CPUs=... RealMemory=...), reached on 127.0.0.1.
node_line="$(slurmd -C | head -n 1)"
[[ "$node_line" == NodeName=* ]] || skip "slurmd -C does not describe this machine: $node_line"
node="${node_line%% *}"
node="${node#NodeName=}"
: >"$tmp/plugstack.conf"
cat >"$conf" <<EOF
ClusterName=dqposetest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge.socket
CredType=cred/munge
StateSaveLocation=$tmp/ctld
SlurmdSpoolDir=$tmp/slurmd
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
PlugStackConfig=$tmp/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

start_daemon "$tmp/log/slurmctld.out" slurmctld -D -c -f "$conf"
start_daemon "$tmp/log/slurmd.out" slurmd -D -f "$conf" -N "$node"
node_idle() { daemons_alive && [ "$(slurm sinfo -h -n "$node" -o %T)" = idle ]; }
wait_for 30 "the node did not become idle (is a daemon refusing to start?)" node_idle

"$dqpose" render "${render_options[@]}" --quiet -o "$tmp/single/frame_%03d.png"

cd "$tmp/array"
job_id="$(slurm "$source_dir/tools/slurm/render_array.sh" --dqpose "$dqpose" 3 "${render_options[@]}" \
  -o "$tmp/array/frame_%03d.png")"
[[ "$job_id" =~ ^[0-9]+$ ]] || fail "render_array.sh printed '$job_id', not a job id"
job_done() { daemons_alive && [ -z "$(slurm squeue -h -j "$job_id")" ]; }
wait_for 60 "job $job_id did not finish" job_done

# Three array tasks, each completed with exit 0 after rendering its own third of the frames.
mapfile -t tasks < <(slurm scontrol -o show job "$job_id")
[ ${#tasks[@]} -eq 3 ] || fail "job $job_id has ${#tasks[@]} array tasks, not 3"
per_task=$((sequence_frames / 3))
for line in "${tasks[@]}"; do
  task="$(sed -n 's/.* ArrayTaskId=\([0-9]*\) .*/\1/p' <<<"$line")"
  state="$(sed -n 's/.* JobState=\([A-Z_]*\) .*/\1/p' <<<"$line")"
  code="$(sed -n 's/.* ExitCode=\([0-9:]*\) .*/\1/p' <<<"$line")"
  echo "array task $task: $state, exit code $code"
  [ "$state" = COMPLETED ] && [ "$code" = 0:0 ] || fail "array task '$task' ended $state with exit code $code"
  expected="frames $((task * per_task)):$(((task + 1) * per_task - 1))"
  grep -q ": $expected\$" "slurm-${job_id}_$task.out" || fail "array task $task did not render $expected"
done
[ "$(ls "$tmp/single" | wc -l)" -eq "$sequence_frames" ] || fail "the single run wrote $(ls "$tmp/single" | wc -l) frames, not $sequence_frames"
same_frames "$tmp/single" "$tmp/array" || fail "the array tasks' frames are not those of the single run"
echo "$sequence_frames frames from 3 array tasks, byte-identical to one run"
