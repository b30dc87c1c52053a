#!/usr/bin/env bash
# Installs the Debian 12 packages ftcmc needs; idempotent, runs apt-get update only when something is
# missing. With arguments, also the packages of those extra groups:
#   fuzz     clang with libFuzzer and its OpenMP runtime (the fuzz targets in tests/fuzz)
#   cluster  Slurm, munge and OpenMPI (the real-engine tests of sharded campaigns)
set -euo pipefail
pkgs=(cmake g++ make pkg-config
      libeigen3-dev libsundials-dev libnlopt-cxx-dev libnlopt-dev
      libhdf5-dev libaec-dev hdf5-tools zlib1g-dev libzip-dev libpugixml-dev libboost-program-options-dev libboost-random-dev
      libgtest-dev libgmock-dev libbenchmark-dev
      python3 python3-dev pybind11-dev python3-h5py python3-numpy python3-matplotlib python3-scipy python3-pandas
      python3-xarray python3-openturns python3-pytest jupyter-nbconvert python3-ipykernel python3-nbclient chromium)
for group in "$@"; do
  case "$group" in
    fuzz) pkgs+=(clang libclang-rt-14-dev libomp-14-dev) ;;
    cluster) pkgs+=(slurmctld slurmd slurm-client munge openmpi-bin) ;;
    *) echo "install-deps: unknown group '$group' (known: fuzz, cluster)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
