#!/bin/sh
# Format 1 in SPLASH: continue a run from one of its HDF5 snapshots for
# a few steps with SnapFormat 1, so that gcturb itself writes a Gadget format-1 snapshot,
# render it with SPLASH (`splash -f gadget`, column 9 = density: projected, i.e. the column
# density in code units, Msun/pc^2 for the scene units) and with gcturb's own map
# (analysis.maps, on the same file and pixel size), and print both peaks in cm^-3 pc.
#
#   sh scripts/splash_compare.sh SETUP PARAM SNAPSHOT.hdf5 WORKDIR [STEPS]
#   e.g. sh scripts/splash_compare.sh cmz paramfiles/cmz/cmz_fiducial_quick.param \
#          /tmp/s3-quick/cmz_fiducial_quick/out/snapshot_010.hdf5 /tmp/s3-splash 10
#
# Writes WORKDIR/splash.png (SPLASH's picture), WORKDIR/gcturb_map.png and the two peaks.
# Format-1 files carry no units: analysis.maps is given the parameter file's, and SPLASH is
# run with --codeunits (its projection of rho is then in Msun/pc^2 here; x 20.23 is cm^-3 pc
# for mu = 2: Msun / (mu m_p pc^3)).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SETUP=$1 PARAM=$2 SNAP=$3 WORK=$4 STEPS=${5:-10}
PYTHON=${PYTHON:-/usr/bin/python3}
mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
rm -rf "$WORK/out"
# The run from the snapshot: TimeBegin = its time, STEPS fixed steps, format-1 snapshots at
# both ends.
t0=$("$PYTHON" -c "import sys; sys.path.insert(0, '$ROOT'); from analysis import snapshot; print(repr(float(snapshot.read_header('$SNAP')['Time'])))")
awk -v ics="$SNAP" -v out="$WORK/out" -v t0="$t0" -v steps="$STEPS" '
  $1 == "MaxSizeTimestep" { dt = $2 }
  { line[NR] = $0; key[NR] = $1 }
  END {
    tmax = t0 + steps * dt
    set["InitCondFile"] = ics; set["OutputDir"] = out; set["ICFormat"] = 3; set["SnapFormat"] = 1
    set["TimeBegin"] = sprintf("%.12g", t0); set["TimeMax"] = sprintf("%.12g", tmax)
    set["TimeOfFirstSnapshot"] = sprintf("%.12g", t0); set["TimeBetSnapshot"] = sprintf("%.12g", steps * dt)
    set["TimeBetStatistics"] = sprintf("%.12g", steps * dt)
    for (i = 1; i <= NR; i++) {
      if (key[i] in set) { printf "%-32s %s\n", key[i], set[key[i]]; done[key[i]] = 1 }
      else if (key[i] != "" && substr(key[i], 1, 1) != "%") print line[i]
    }
    for (k in set) if (!(k in done)) printf "%-32s %s\n", k, set[k]
  }' "$PARAM" > "$WORK/format1.param"
(cd "$WORK" && OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np 2 \
  "$ROOT/build/$SETUP/gcturb" "$WORK/format1.param" > run.log 2>&1) || { tail -20 "$WORK/run.log"; exit 1; }
snap=$(ls "$WORK"/out/snapshot_* | tail -1)
echo "gcturb wrote $snap ($(wc -c < "$snap") bytes, format 1)"
# SPLASH: x, y, render column 9 (density), projected; the pixel map as text for its peak.
(cd "$WORK" && splash -f gadget "$snap" -x 1 -y 2 -r 9 --codeunits -o ascii -dev splash.png > splash.log 2>&1)
pix=$(ls -t "$WORK"/"$(basename "$snap")"_*columndensity_proj.pix | head -1)
# gcturb's map of the same file, with the parameter file's units and the pixel size of SPLASH's
ul=$(awk '$1 == "UnitLength_in_cm" {print $2}' "$PARAM")
um=$(awk '$1 == "UnitMass_in_g" {print $2}' "$PARAM")
uv=$(awk '$1 == "UnitVelocity_in_cm_per_s" {print $2}' "$PARAM")
mu=$(awk '$1 == "MeanMolecularWeight" {print $2}' "$PARAM")
"$PYTHON" - "$ROOT" "$pix" "$snap" "$WORK" "$ul" "$um" "$uv" "$mu" <<'EOF'
import json, subprocess, sys
import numpy as np
root, pix, snap, work, ul, um, uv, mu = sys.argv[1:]
head = [line for line in open(pix).read().split("\n")[:12] if line.startswith("#")]


def header_numbers(label):
    """The numbers after the '=' signs of SPLASH's header line holding `label`."""
    line = next(line for line in head if label in line)
    return [float(part.split()[0]) for part in line.split("=")[1:]]


x0, x1 = header_numbers("x axis")
y0, y1 = header_numbers("y axis")
nx, ny = (int(w) for w in next(line for line in head if "2D pixel array" in line).split("array")[1].split()[0:3:2])
sigma = np.loadtxt(pix, comments="#")
if "log column density" in next(line for line in head if "column density" in line):
    sigma = 10.0 ** sigma  # SPLASH chose a log colour scale: the pixel map is log10 then
msun_pc2_to_n = float(um) / (float(mu) * 1.67262192e-24 * float(ul) ** 3)  # Msun/pc^2 -> cm^-3 pc
width = max(x1 - x0, y1 - y0)
npix = int(round(width / ((x1 - x0) / nx)))
subprocess.run([sys.executable, "-m", "analysis.maps", snap, "--inclination", "0", "--npix", str(npix),
                "--width", repr(width), "--center", repr((x0 + x1) / 2), repr((y0 + y1) / 2), "0",
                "--unit-length-cm", ul, "--unit-mass-g", um, "--unit-velocity-cm-per-s", uv, "--mu", mu,
                "--output", work + "/gcturb_map"], cwd=root, check=True, capture_output=True)
meta = json.load(open(work + "/gcturb_map.json"))["panels"][0]
print(f"SPLASH: {nx} x {ny} pixels over x {x0:.1f}..{x1:.1f}, y {y0:.1f}..{y1:.1f} pc; peak {sigma.max():.5g} Msun/pc^2 "
      f"= {sigma.max() * msun_pc2_to_n:.5g} cm^-3 pc")
print(f"gcturb (analysis.maps): {npix} x {npix} pixels of {width / npix:.3f} pc; peak {meta['max_cm3_pc']:.5g} cm^-3 pc")
print(f"ratio SPLASH / gcturb peak: {sigma.max() * msun_pc2_to_n / meta['max_cm3_pc']:.4f}")
EOF
echo "pictures: $WORK/splash.png $WORK/gcturb_map.png"
