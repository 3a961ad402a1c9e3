#!/bin/sh
# Installs the Debian 12 packages gcturb needs that are missing, and says what it installs.
#   sh scripts/install-deps.sh build   compiler, Open MPI, HDF5, FFTW, GSL
#   sh scripts/install-deps.sh test    the above + GoogleTest, the Python modules of the tests and
#                                      analysis (and setuptools and venv, to pip-install it), and yt and
#                                      SPLASH, the readers the files are checked with
#   sh scripts/install-deps.sh demo    the same as test (the demo draws with matplotlib)
set -u
what=${1:-build}
build_pkgs="g++ make pkg-config libopenmpi-dev openmpi-bin libhdf5-dev libfftw3-dev libfftw3-mpi-dev libgsl-dev"
test_pkgs="$build_pkgs libgtest-dev python3 python3-numpy python3-h5py python3-pytest python3-scipy python3-matplotlib python3-sklearn python3-yt python3-setuptools python3-venv splash hdf5-tools binutils"
demo_pkgs="$test_pkgs"
case "$what" in
  build) pkgs=$build_pkgs ;;
  test) pkgs=$test_pkgs ;;
  demo) pkgs=$demo_pkgs ;;
  *) echo "install-deps.sh: unknown set '$what' (build, test or demo)" >&2; exit 2 ;;
esac

if ! command -v dpkg-query >/dev/null 2>&1; then
  echo "install-deps.sh: this is not a Debian system; install the equivalents of: $pkgs" >&2
  exit 0
fi
missing=""
for p in $pkgs; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0

echo "gcturb needs these Debian packages, which are missing:$missing"
if [ "$(id -u)" != 0 ]; then
  echo "install-deps.sh: not root; run:  sudo apt-get update && sudo apt-get install -y$missing" >&2
  exit 1
fi
echo "installing them with apt-get ..."
export DEBIAN_FRONTEND=noninteractive
if ! apt-get update -q >/tmp/gcturb-apt-update.log 2>&1; then
  echo "install-deps.sh: 'apt-get update' failed (see /tmp/gcturb-apt-update.log)" >&2
  exit 1
fi
if ! apt-get install -y -q --no-install-recommends $missing >/tmp/gcturb-apt-install.log 2>&1; then
  echo "install-deps.sh: 'apt-get install$missing' failed (see /tmp/gcturb-apt-install.log)" >&2
  tail -5 /tmp/gcturb-apt-install.log >&2
  exit 1
fi
echo "installed:$missing"
