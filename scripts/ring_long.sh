#!/bin/sh
# One ring run of thesis Table 3.1 to the thesis's 200 Myr (§3.4) at the quick runs' 3e4
# particles: the run's _quick parameter file with individual time steps under the thesis's
# 1-kyr step as a floor (docs/thesis_comparison.md, "Ring rows"), 5-Myr snapshots, a restart
# set every 30 minutes. Run it again with the same arguments to continue from the newest set.
#
#   sh scripts/ring_long.sh RUN DIR [RANKS] [MIN_STEP] [WATCHDOG]
#
# RUN: a file paramfiles/ring/RUN_quick.param (SBLT, FBHT, ...); DIR: the run's directory
# (DIR/output holds its snapshots); RANKS: 1 unless given; MIN_STEP: MinSizeTimestep in code
# units, the 1-kyr step unless given; WATCHDOG: WatchdogOn, 1 unless given (0: the run goes
# on where gas that the floor cannot follow jumps, as the thesis's code, which has no
# watchdog, did; docs/thesis_comparison.md, "Ring rows"). Builds build/<setup>/ first when it
# is missing.
set -eu
run=$1 dir=$2 ranks=${3:-1} min_step=${4:-0.001022712} watchdog=${5:-1}
root=$(cd "$(dirname "$0")/.." && pwd)
quick=$root/paramfiles/ring/${run}_quick.param
[ -f "$quick" ] || { echo "ring_long.sh: no $quick" >&2; exit 2; }
# The setup and the ICs' options are the quick file's own commands (its header lines 3-4).
setup=$(sed -n 's/^% make SETUP=\([a-z_]*\).*/\1/p' "$quick")
ic_options=$(sed -n 's/^% build\/[a-z_]*\/gcturb-ics ring \(.*\) -o .*/\1/p' "$quick")
[ -n "$setup" ] && [ -n "$ic_options" ] || { echo "ring_long.sh: $quick has no make/gcturb-ics header" >&2; exit 2; }
[ -x "$root/build/$setup/gcturb" ] || make -C "$root" -j2 SETUP="$setup" all
mkdir -p "$dir"
cd "$dir"
if ls output/restart-*.set >/dev/null 2>&1; then
  flag=1
else
  [ -f ics.hdf5 ] || "$root/build/$setup/gcturb-ics" ring $ic_options -o ics
  # Every key set below is taken out of the quick file first, so that each appears once.
  grep -v -E '^(InitCondFile|OutputDir|TimeMax|TimeBetSnapshot|TimeBetStatistics|MaxSizeTimestep|MinSizeTimestep|ErrTolForceAcc|IndividualTimesteps|ErrTolIntAccuracy|NoStopBelowMinTimestep|SourceTimestep|CpuTimeBetRestartFile|WatchdogOn)[[:space:]]' \
    "$quick" > run.param
  cat >> run.param <<EOF
InitCondFile                ics.hdf5
OutputDir                   output
TimeMax                     204.5424         % 200 Myr
TimeBetSnapshot             5.11356          % 5 Myr
TimeBetStatistics           1.022712         % 1 Myr
IndividualTimesteps         1
MaxSizeTimestep             0.032726784      % 32 kyr
MinSizeTimestep             $min_step
NoStopBelowMinTimestep      1                % the floor: no particle steps below MinSizeTimestep
SourceTimestep              0.001022712      % the kicks every N_t x 1 kyr, as with the fixed step
ErrTolIntAccuracy           0.025
ErrTolForceAcc              0.005
CpuTimeBetRestartFile       1800
WatchdogOn                  $watchdog
EOF
  flag=0
fi
exec nice -n 19 mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$root/build/$setup/gcturb" run.param $flag
