#!/usr/bin/env bash
# A real Slurm test (CI runs it after the tests, with the binary they built). It installs
# Debian's slurmctld, slurmd, slurm-client and munge, starts a one-node cluster on this
# machine as root with its state, spool, sockets and logs in a temporary directory, and:
#
#  1. runs the README's cluster recipe (the block between the slurm-recipe markers, with
#     its shared directory replaced by a temporary one): the smoke experiment as a 4-task
#     array of contrib/slurm/experiment.sbatch with --resume and `sbatch --wait`, then
#     `experiment status`; the directory must be byte-identical to a single-process run;
#  1b. runs a --vary sweep (4 points) as a 3-task array and compares it with one process,
#      and again with REDROCK_THREADS=2 (each NE run on 2 threads);
#  1c. submits that sweep twice without waiting (a double sbatch, one-task arrays, so both
#     run at once): every task exits 0 or 3, and the directory is byte-identical to one
#     process's and passes `verify`;
#  2. submits a longer experiment the same way (quick preset, structure 3, one run per
#     cell: 27 heuristic runs and two NE runs of 30 generations, about 15 s each, so a
#     task is reliably mid-run), scancels the task running the conventional NE run once
#     its .partial holds a checkpoint, checks `experiment status` reports it partial (exit
#     3), resubmits the same array, and checks the resumed directory is byte-identical to
#     a single-process run too;
#  3. shuts the cluster down by the PIDs it started and removes the temporary directory.
#
# Everything after the install runs in a network namespace with loopback only, so no daemon
# it starts can be reached from another machine.
#
# Usage: bash tests/slurm/run.sh            (as root; REDROCK=path overrides the binary)
# Every wait has a timeout; on failure the daemons' logs and the tasks' output are printed.
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
redrock=${REDROCK:-$repo/target/debug/redrock}
started_at=${REDROCK_SLURM_STARTED_AT:-$(date +%s)}

say() { printf '[slurm-test %3ss] %s\n' "$(($(date +%s) - started_at))" "$*"; }
die() {
    say "FAIL: $*" >&2
    exit 1
}

[ "$(id -u)" = 0 ] || die "must run as root (it installs packages and runs slurmd as root)"
[ -x "$redrock" ] || die "no binary at $redrock: build it first (cargo test --workspace --locked --no-run)"
redrock=$(cd "$(dirname "$redrock")" && pwd)/$(basename "$redrock")

# --- install ---------------------------------------------------------------------------
packages=(slurmctld slurmd slurm-client munge)
installed=$(dpkg-query -W -f='${Status}\n' "${packages[@]}" 2>/dev/null | grep -c '^install ok installed$' || true)
if [ "$installed" = ${#packages[@]} ]; then
    say "packages already installed: ${packages[*]}"
else
    say "installing ${packages[*]}"
    # The packages' maintainer scripts would start system daemons; this test starts its own.
    # A policy-rc.d that forbids starts, if the machine has none (removed after install).
    own_policy=
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
        chmod +x /usr/sbin/policy-rc.d
        own_policy=1
    fi
    export DEBIAN_FRONTEND=noninteractive
    ok=1
    timeout 600 apt-get update -qq || ok=
    [ -n "$ok" ] && { timeout 600 apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null || ok=; }
    [ -n "$own_policy" ] && rm -f /usr/sbin/policy-rc.d
    [ -n "$ok" ] || die "apt-get could not install ${packages[*]}"
fi
for tool in munged mungekey slurmctld slurmd sbatch squeue scancel scontrol sinfo; do
    command -v "$tool" >/dev/null || die "$tool not found after installing ${packages[*]}"
done
say "$(slurmctld -V)"

# --- a network of its own ----------------------------------------------------------------
# slurmctld and slurmd listen on every interface (Slurm has no bind address that does not
# depend on what the host name resolves to), and munge's credentials are all that guards
# them. So the cluster runs in a network namespace with loopback only: nothing this test
# starts can be reached from another machine. The install above needed the network; the
# script starts again inside the namespace, where the packages are found installed.
if [ -z "${REDROCK_SLURM_NETNS:-}" ]; then
    say "starting again in a network namespace with loopback only (unshare --net)"
    exec unshare --net -- env REDROCK_SLURM_NETNS=1 REDROCK_SLURM_STARTED_AT="$started_at" \
        REDROCK="$redrock" bash "$0" "$@"
fi
ip link set lo up
# slurmctld looks its listening address up with AI_ADDRCONFIG, which glibc answers only when
# an IPv4 address other than 127.0.0.1 is configured ("Name or service not known" on bare
# loopback). A second loopback address is one, and is still loopback.
ip addr add 127.0.0.2/8 dev lo
others=$(ip -o link show | awk -F': ' '$2 != "lo" { print $2 }')
[ -z "$others" ] || die "the namespace has interfaces besides loopback: $others"

# --- the cluster -------------------------------------------------------------------------
work=$(mktemp -d "${TMPDIR:-/tmp}/redrock-slurm.XXXXXX")
chmod 700 "$work"
mkdir -p "$work"/{munge,etc,state,spool,log,run,submit,exp}
declare -A pid=()
child= # the long command running now (see bg)

# bg LOG COMMAND...: runs COMMAND in the background with its output in LOG and waits for
# it, so that a signal to this script (a CI timeout) is handled at once, not after the
# command; cleanup stops it by its PID. (Redirecting around the call instead would send
# the cleanup's own output to LOG too.)
bg() {
    local log=$1
    shift
    "$@" >"$log" 2>&1 &
    child=$!
    local rc=0
    wait "$child" || rc=$?
    child=
    return "$rc"
}

show_logs() {
    for f in "$work"/log/* "$work"/submit/*.out; do
        [ -f "$f" ] || continue
        echo "----- $f (last 60 lines)"
        tail -n 60 "$f"
    done
}

stop() { # name: TERM, wait up to 15 s, then KILL
    local name=$1 p=${pid[$1]:-}
    [ -n "$p" ] || return 0
    if kill -0 "$p" 2>/dev/null; then
        kill -TERM "$p" 2>/dev/null || true
        for _ in $(seq 150); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        if kill -0 "$p" 2>/dev/null; then
            say "$name (pid $p) ignored SIGTERM; SIGKILL"
            kill -KILL "$p" 2>/dev/null || true
        fi
    fi
    wait "$p" 2>/dev/null || true
    kill -0 "$p" 2>/dev/null && say "WARNING: $name (pid $p) still running"
    unset "pid[$name]"
}

cleanup() {
    local status=$?
    set +e
    if [ -n "$child" ] && kill -0 "$child" 2>/dev/null; then
        kill -TERM "$child" 2>/dev/null
        wait "$child" 2>/dev/null
    fi
    if [ "$status" != 0 ]; then
        say "failed (exit $status); logs follow"
        show_logs
    fi
    # Every job of this private cluster is this script's (the README recipe submits one).
    local ids
    ids=$([ -n "${pid[slurmctld]:-}" ] && squeue -h -o %A 2>/dev/null)
    if [ -n "$ids" ]; then
        say "cancelling jobs still queued: $(echo $ids)"
        scancel $ids 2>/dev/null
        for _ in $(seq 100); do
            [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
            sleep 0.3
        done
    fi
    # Processes of job steps still alive (slurmd could not reach them): by the PIDs Slurm
    # lists for this node, before slurmd goes.
    if [ -n "${pid[slurmd]:-}" ]; then
        for p in $(scontrol listpids 2>/dev/null | awk 'NR > 1 && $1 ~ /^[0-9]+$/ { print $1 }'); do
            say "killing leftover job process $p"
            kill -KILL "$p" 2>/dev/null
        done
    fi
    stop slurmd
    stop slurmctld
    stop munged
    rm -rf "$work"
    [ -e "$work" ] && say "WARNING: could not remove $work"
    say "cluster stopped (by the PIDs this script started), $work removed"
    exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

task_times() { # job id: one line per array task, start and end (for the CI log)
    scontrol -o show job "$1" 2>/dev/null | tr ' ' '\n' |
        awk -F= '$1 == "ArrayTaskId" { t = $2 } $1 == "JobState" { st = $2 }
                 $1 == "StartTime" { s = $2 } $1 == "EndTime" { printf "    task %s %s %s -> %s\n", t, st, s, $2 }' |
        sort -n -k2
}

wait_for() { # seconds, description, command...: polls every 0.5 s
    local seconds=$1 what=$2
    shift 2
    local deadline=$(($(date +%s) + seconds))
    until "$@"; do
        [ "$(date +%s)" -lt "$deadline" ] || die "timed out after ${seconds}s waiting for $what"
        sleep 0.5
    done
}

free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

host=$(hostname -s)
cpus=$(nproc)
ctld_port=$(free_port)
slurmd_port=$(free_port)
[ "$ctld_port" != "$slurmd_port" ] || slurmd_port=$((ctld_port + 1))
socket=$work/munge/munge.socket.2

say "munge: key, daemon"
mungekey -c -k "$work/munge/munge.key"
chmod 600 "$work/munge/munge.key"
munged -F --force --key-file="$work/munge/munge.key" --socket="$socket" \
    --pid-file="$work/run/munged.pid" --log-file="$work/log/munged.log" \
    --seed-file="$work/munge/munged.seed" >>"$work/log/munged.log" 2>&1 &
pid[munged]=$!
wait_for 30 "munged's socket" test -S "$socket"

export SLURM_CONF=$work/etc/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=redrockci
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
SwitchType=switch/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
ReturnToService=2
KillWait=5
MinJobAge=600
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

say "slurmctld and slurmd ($host, $cpus CPUs, ports $ctld_port/$slurmd_port)"
slurmctld -D -i -f "$SLURM_CONF" >>"$work/log/slurmctld.out" 2>&1 &
pid[slurmctld]=$!
ctld_up() { scontrol ping >/dev/null 2>&1; }
wait_for 60 "slurmctld to answer" ctld_up
slurmd -D -f "$SLURM_CONF" >>"$work/log/slurmd.out" 2>&1 &
pid[slurmd]=$!
node_idle() { [ "$(sinfo -h -n "$host" -o %t 2>/dev/null)" = idle ]; }
wait_for 90 "node $host to be idle" node_idle
say "cluster up: $(sinfo -h -o '%P %D %t %C')"

# --- 1: the README recipe ---------------------------------------------------------------
# The block between the markers, as a user would paste it, with its one site-specific
# value (the shared directory) replaced. Task logs go to the submit directory.
recipe=$(awk '/<!-- slurm-recipe -->/ { on = 1; next } /<!-- \/slurm-recipe -->/ { on = 0 } on' \
    "$repo/README.md" | grep -v '^```')
[ -n "$recipe" ] || die "README.md has no slurm-recipe block"
grep -q '^exp=/shared/' <<<"$recipe" || die "the README recipe does not start with exp=/shared/..."
smoke=$work/exp/smoke
recipe=$(sed "s|^exp=/shared/[^ ]*|exp=$smoke|" <<<"$recipe")
ln -s "$repo/contrib" "$work/submit/contrib"
export PATH="$(dirname "$redrock"):$PATH"
[ "$(command -v redrock)" = "$redrock" ] || die "redrock on PATH is not $redrock"

say "single-process reference: smoke experiment"
bg "$work/log/smoke-single.log" timeout 600 "$redrock" sim experiment --preset smoke \
    --out "$work/exp/smoke-single" --jobs "$cpus" || die "the single-process smoke run failed"

say "README recipe:"
sed 's/^/    | /' <<<"$recipe"
t0=$(date +%s)
run_recipe() { cd "$work/submit" && exec timeout 900 bash -euo pipefail -c "$recipe"; }
bg "$work/log/recipe.out" run_recipe ||
    { cat "$work/log/recipe.out"; die "the README recipe failed"; }
sed 's/^/    > /' "$work/log/recipe.out"
say "recipe done in $(($(date +%s) - t0)) s"
recipe_job=$(sed -n 's/^Submitted batch job \([0-9]*\).*/\1/p' "$work/log/recipe.out" | head -1)
[ -n "$recipe_job" ] && task_times "$recipe_job"
diff -r "$work/exp/smoke-single" "$smoke" >"$work/log/diff-smoke" ||
    { head -20 "$work/log/diff-smoke"; die "sharded smoke experiment differs from the single-process run"; }
n=$(find "$smoke" -type f | wc -l)
[ "$n" = 291 ] || die "smoke experiment has $n files, expected 291 (experiment.toml and 290 runs)"
say "4 Slurm tasks == single process: $n files byte-identical"

# --- 1b: a --vary sweep as a job array ------------------------------------------------------
# The shards split all runs of all points: 3 tasks, 4 points of 28 runs each.
sweep=(--preset smoke --methods heuristic,conventional --structures 2
    --vary world.valued_rocks=800,3000 --vary model.discovery=algorithm,activities)
say "single-process reference: sweep ${sweep[*]}"
bg "$work/log/sweep-single.log" timeout 600 "$redrock" sim experiment "${sweep[@]}" \
    --out "$work/exp/sweep-single" --jobs "$cpus" || die "the single-process sweep failed"
cd "$work/submit"
bg "$work/log/sweep-array.out" timeout 600 sbatch --wait --array=1-3 --cpus-per-task=1 \
    contrib/slurm/experiment.sbatch "$work/exp/sweep" "${sweep[@]}" ||
    { cat "$work/log/sweep-array.out"; die "the sweep's array failed"; }
diff -r "$work/exp/sweep-single" "$work/exp/sweep" >"$work/log/diff-sweep" ||
    { head -20 "$work/log/diff-sweep"; die "the sharded sweep differs from the single-process run"; }
"$redrock" sim experiment status "$work/exp/sweep" >"$work/log/sweep-status.out" ||
    die "experiment status says the sweep is not complete"
n=$(find "$work/exp/sweep" -name '*.mcap' | wc -l)
[ "$n" = 112 ] || die "the sweep has $n runs, expected 112 (4 points x 28)"
say "a sweep as 3 Slurm tasks == single process: $n runs byte-identical, status complete"

# --- 1b': the same sweep with each NE run on 2 threads (REDROCK_THREADS) --------------------
say "the sweep's array again, REDROCK_THREADS=2 --cpus-per-task=2"
bg "$work/log/sweep-threads.out" env REDROCK_THREADS=2 timeout 600 sbatch --wait --array=1-2 \
    --cpus-per-task=2 contrib/slurm/experiment.sbatch "$work/exp/sweep-threads" "${sweep[@]}" ||
    { cat "$work/log/sweep-threads.out"; die "the threaded sweep's array failed"; }
diff -r -x '.*.mcap.threads' "$work/exp/sweep-single" "$work/exp/sweep-threads" \
    >"$work/log/diff-sweep-threads" ||
    { head -20 "$work/log/diff-sweep-threads"; die "the threaded sweep differs from the single-process run"; }
n=$(find "$work/exp/sweep-threads" -name '.conventional-*.mcap.threads' | wc -l)
[ "$n" = 4 ] || die "the threaded sweep has $n threads records, expected 4 (one per NE run)"
"$redrock" sim experiment status "$work/exp/sweep-threads" >"$work/log/sweep-threads-status.out" ||
    die "experiment status says the threaded sweep is not complete"
say "the sweep on 2 threads per run == single process, each NE run's threads recorded"

# --- 1c: the same sweep submitted twice at once (a double sbatch) ---------------------------
# Both arrays write one directory; each run is written by one task, the other skips it
# ("held by another process") and exits 0, or 3 when a run it skipped was not finished yet.
double=$work/exp/sweep-double
# One-task arrays, each over the whole sweep: on this 2-CPU node both run at once and walk
# the same runs (two 3-task arrays ran one after the other here, and never met on a run).
say "submitting the sweep's array twice without waiting"
first=$(REDROCK_SHARDS=1 sbatch --parsable --array=1 --cpus-per-task=1 \
    contrib/slurm/experiment.sbatch "$double" "${sweep[@]}")
second=$(REDROCK_SHARDS=1 sbatch --parsable --array=1 --cpus-per-task=1 \
    contrib/slurm/experiment.sbatch "$double" "${sweep[@]}")
first=${first%%;*}
second=${second%%;*}
both_done() { [ -z "$(squeue -h -j "$first,$second" -o %i 2>/dev/null)" ]; }
wait_for 600 "arrays $first and $second to finish" both_done
task_times "$first"
task_times "$second"
codes=$(for j in "$first" "$second"; do
    scontrol -o show job "$j" 2>/dev/null | tr ' ' '\n' | sed -n 's/^ExitCode=//p'
done | sort | uniq -c | tr '\n' ' ')
say "task exit codes (count code:signal): $codes"
for j in "$first" "$second"; do
    scontrol -o show job "$j" | tr ' ' '\n' | sed -n 's/^ExitCode=//p' | grep -vqE '^(0|3):0$' &&
        die "a task of array $j exited other than 0 or 3: $codes"
done
skips=$(cat "$work/submit"/redrock-experiment-{"$first","$second"}_*.out | grep -c "held by another process, skipped" || true)
diff -r "$work/exp/sweep-single" "$double" >"$work/log/diff-double" ||
    { head -20 "$work/log/diff-double"; die "the doubly submitted sweep differs from the single-process run"; }
"$redrock" sim experiment verify "$double" >"$work/log/double-verify.out" ||
    { cat "$work/log/double-verify.out"; die "experiment verify finds corrupt runs after the double submission"; }
leftover=$(find "$double" -name '*.lock' -o -name '*.partial' -o -name '*.corrupt*' | wc -l)
[ "$leftover" = 0 ] || die "the double submission left $leftover lock, partial or corrupt files"
say "the sweep submitted twice == single process: byte-identical, verified, $skips runs skipped as held by the other array"

# --- 2: kill one task mid-run, resubmit ----------------------------------------------------
long=(--preset quick --structures 3 --runs 1)
killed=$work/exp/killed
target=conventional-s3-r00.mcap # grid index 27: shard 4 of 4 (27 mod 4 = 3)
say "single-process reference: ${long[*]}"
bg "$work/log/long-single.log" timeout 900 "$redrock" sim experiment "${long[@]}" \
    --out "$work/exp/long-single" --jobs "$cpus" || die "the single-process quick run failed"

say "submitting ${long[*]} as 4 tasks; will scancel task 4 (runs $target)"
cd "$work/submit"
job=$(sbatch --parsable --array=1-4 --cpus-per-task=1 contrib/slurm/experiment.sbatch \
    "$killed" "${long[@]}")
job=${job%%;*}
generations_done() { # of the target's .partial, from `experiment status --format json`
    # (status exits 3 while the grid is incomplete: not a failure here)
    { "$redrock" sim experiment status "$killed" --format json 2>/dev/null || true; } | python3 -c '
import json, sys
s = json.load(sys.stdin)
print(max([p["generations_done"] or 0 for c in s["cells"] for p in c["partial_runs"]
           if p["file"] == sys.argv[1]] or [-1]))' "$target"
}
has_checkpoint() { [ "$(generations_done 2>/dev/null || echo -1)" -ge 5 ]; } # quick: every 5
wait_for 300 "$target to reach its first checkpoint (generation 5)" has_checkpoint
reached=$(generations_done)
scancel "${job}_4"
say "scancel ${job}_4 at generation $reached of 30"
array_done() { [ -z "$(squeue -h -j "$job" -o %i 2>/dev/null)" ]; }
wait_for 300 "the rest of array $job to finish" array_done
task_times "$job"
[ -f "$killed/$target.partial" ] && [ ! -e "$killed/$target" ] ||
    die "task 4 was not killed mid-run: $target finished (or has no .partial)"
grep -q CANCELLED "$work/submit/redrock-experiment-${job}_4.out" ||
    die "task 4's log does not say it was cancelled"
set +e
"$redrock" sim experiment status "$killed" >"$work/log/status-killed" 2>&1
code=$?
set -e
sed 's/^/    > /' "$work/log/status-killed"
[ "$code" = 3 ] || die "status after the kill exited $code, expected 3 (not complete)"
grep -q "$target  [0-9]* of 30 generations done" "$work/log/status-killed" ||
    die "status does not list $target as partial with its generation"

say "resubmitting the same array (--resume)"
t0=$(date +%s)
bg "$work/log/resubmit.out" timeout 900 sbatch --wait --array=1-4 --cpus-per-task=1 \
    contrib/slurm/experiment.sbatch "$killed" "${long[@]}" ||
    { cat "$work/log/resubmit.out"; die "the resubmitted array failed"; }
say "resubmitted array done in $(($(date +%s) - t0)) s"
task_times "$(sed -n 's/^Submitted batch job \([0-9]*\).*/\1/p' "$work/log/resubmit.out" | head -1)"
cd "$repo"
"$redrock" sim experiment status "$killed" >/dev/null || die "status after the resubmission is not complete"
# The resumed run keeps the time of its killed segment for `status`, in a hidden file beside
# it that is not part of the results: exactly one, then everything else is equal.
earlier=$(find "$killed" -name '.*.mcap.earlier')
{ [ "$(printf '%s\n' "$earlier" | grep -c .)" = 1 ] && grep -q '^seconds_before = ' "$earlier"; } ||
    die "the resumed run did not keep its earlier segment's time (found: ${earlier:-none})"
diff -r -x '.*.mcap.earlier' "$work/exp/long-single" "$killed" >"$work/log/diff-killed" ||
    { head -20 "$work/log/diff-killed"; die "killed-and-resubmitted experiment differs from the single-process run"; }
say "killed task resumed: $(find "$killed" -type f ! -name '.*.mcap.earlier' | wc -l) files byte-identical to the single-process run, $(basename "$earlier") kept"
say "PASS in $(($(date +%s) - started_at)) s"
