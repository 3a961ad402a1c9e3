#!/bin/sh
# The thesis's ch. 2 measurements on a CMZ run's snapshots, one analysis command each
# (docs/figures/cmz_quick/README.md): maps (Figs. 2.2-2.4), density PDF (2.11-2.15), angular
# momentum (2.6-2.7), Sigma(r) and M(<r) with Mdot (2.8-2.9), inflow, turbulent viscosity
# (eq. 2.12), the ring/disk edges along +x, dense streams, and a time series. The stream parameters
# (n >= 300 cm^-3, eps 5 pc) suit a quick run of 200 particles per cloud; thesis §4.4.4 has
# n >= 1e5 cm^-3, eps 0.05 pc for the CND.
#   sh scripts/cmz_figures.sh SNAPSHOT_DIR OUT_DIR
set -eu
SNAPS=$1
OUT=$2
PY=${PYTHON:-/usr/bin/python3}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
cd "$ROOT"
all=$(ls "$SNAPS"/snapshot_*.hdf5)
last=$(echo "$all" | tail -1)
$PY -m analysis.maps "$last" --inclination 0 90 --width 500 --vmin 1 --vmax 1e6 -o "$OUT/maps"
$PY -m analysis.pdf $all -o "$OUT/density_pdf"
$PY -m analysis.angular_momentum $all -o "$OUT/angular_momentum"
$PY -m analysis.profiles $all --rmax 250 --radius 30 100 -o "$OUT/profiles"
$PY -m analysis.inflow $all --radius 30 100 -o "$OUT/inflow"
$PY -m analysis.viscosity $all --radius 30 100 -o "$OUT/viscosity"
$PY -m analysis.ring $all --range 10 250 -o "$OUT/ring"
$PY -m analysis.streams "$last" --nmin 300 --rmin 10 --eps 5 --inclination 0 -o "$OUT/streams"
$PY -m analysis.series -o "$OUT/series_pdf" pdf $all
echo "figures and tables in $OUT"
