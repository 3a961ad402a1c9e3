#!/bin/sh
# make demo: the CMZ of thesis ch. 2 at small scale, from nothing to pictures.
#   1. installs the Debian packages that are missing (scripts/install-deps.sh demo)
#   2. builds SETUP=cmz
#   3. makes 100 clouds of 200 particles (2e4, --scale 0.02; thesis §2.4 has 1e6)
#   4. runs paramfiles/cmz/cmz_fiducial_quick.param under mpirun -np 2, stopped at 4 Myr
#      (DEMO_MYR; the quick run itself goes to 5 Myr): 4000 fixed 1000-yr steps with the fiducial turbulence (N_t = 2, 1e47 erg), P_ext = 1e-10, the bar
#      rotating at 40 km/s/kpc; an orbit at 100 pc takes ~6 Myr, so the clouds shear
#   5. draws face-on and edge-on column-density maps (log colour, cm^-3 pc, as thesis Figs.
#      2.2-2.4) of the first and last snapshots with analysis/maps.py
# Everything goes to $DEMO_DIR (default demo-output/); the last lines say where and how long.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
DEMO_DIR=${DEMO_DIR:-demo-output}
# The scene: the fiducial CMZ (SETUP=cmz); DEMO_SETUP=cmz_noturb DEMO_RUN=cmz_noturb_quick
# shows the thesis's no-turbulence comparison run instead (§2.6).
SETUP=${DEMO_SETUP:-cmz}
RUN=${DEMO_RUN:-cmz_fiducial_quick}
JOBS=${JOBS:-2}
PYTHON=${PYTHON:-/usr/bin/python3}
MPIRUN="mpirun --allow-run-as-root --oversubscribe -np 2"
# one thread per rank: 2 ranks fill the 2 cores
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
start=$(date +%s)
stamp() { echo "[demo $(( $(date +%s) - start )) s] $*"; }

sh scripts/install-deps.sh demo
stamp "building SETUP=$SETUP"
make --no-print-directory -j"$JOBS" SETUP="$SETUP" all
mkdir -p "$DEMO_DIR"
run="$ROOT/$DEMO_DIR"
stamp "initial conditions: build/$SETUP/gcturb-ics cmz --scale 0.02 --cube-points 32"
(cd "$run" && "$ROOT/build/$SETUP/gcturb-ics" cmz --scale 0.02 --cube-points 32 -o cmz_quick_ics)
rm -rf "$run/output/$RUN"
# The quick run's parameters with TimeMax at DEMO_MYR (a whole number of its fixed steps).
MYR=${DEMO_MYR:-4}
dt=$(awk '$1 == "MaxSizeTimestep" {print $2}' "paramfiles/cmz/$RUN.param")
# code time unit pc/(km/s) = 0.977792 Myr
tmax=$(awk -v dt="$dt" -v myr="$MYR" 'BEGIN {printf "%.10g", int(myr / 0.977792221 / dt + 0.5) * dt}')
awk -v tmax="$tmax" -v myr="$MYR" '$1 == "TimeMax" {printf "%-27s %s  %% %s Myr (make demo)\n", "TimeMax", tmax, myr; next} {print}' \
  "paramfiles/cmz/$RUN.param" > "$run/$RUN.param"
stamp "running: $MPIRUN build/$SETUP/gcturb $DEMO_DIR/$RUN.param (paramfiles/cmz/$RUN.param to $MYR Myr; log: $DEMO_DIR/run.log)"
(cd "$run" && $MPIRUN "$ROOT/build/$SETUP/gcturb" "$run/$RUN.param" > run.log 2>&1) || {
  tail -20 "$run/run.log" >&2; echo "demo: the run failed (log: $DEMO_DIR/run.log)" >&2; exit 1; }
snaps=$(ls "$run"/output/"$RUN"/snapshot_*.hdf5)
first=$(echo "$snaps" | head -1)
last=$(echo "$snaps" | tail -1)
stamp "maps of $(basename "$first") and $(basename "$last")"
pngs=""
for s in "$first" "$last"; do
  t=$(basename "$s" .hdf5)
  for view in 0:faceon 90:edgeon; do
    inc=${view%%:*}
    name=${view#*:}
    # the same colour range for every picture (cm^-3 pc), so that they compare
    "$PYTHON" -m analysis.maps "$s" --inclination "$inc" --width 500 --npix 400 --vmin 1 --vmax 1e6 \
      --output "$run/${RUN}_${t}_${name}" > /dev/null
    pngs="$pngs $run/${RUN}_${t}_${name}.png"
  done
done
elapsed=$(( $(date +%s) - start ))
echo
echo "demo: done in ${elapsed} s: 2e4-particle CMZ ($RUN, SETUP=$SETUP) run for $tmax code time units ($MYR Myr) on 2 ranks"
echo "  snapshots (HDF5):  $run/output/$RUN/"
echo "  run log:           $run/run.log and $run/output/$RUN/{info,energy,timings,cpu}.txt"
echo "  column density (log, cm^-3 pc), face-on and edge-on, first and last snapshot:"
for p in $pngs; do echo "    $p"; done
