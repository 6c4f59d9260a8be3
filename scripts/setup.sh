#!/usr/bin/env bash
# Installs what gi needs on a fresh Debian machine, idempotently. HDF5 is compiled into gi
# from the hdf5 crate's bundled source (a current 2.x library on every machine, no system
# libhdf5), which needs a C compiler and CMake >= 3.26: Debian's cmake is older, so the
# PyPI cmake package is installed and linked onto the PATH when no cmake that new is there.
# Rust comes from the machine's toolchain. Python (for the h5py/swiftsimio compatibility
# test) is optional; that test installs its modules itself.
set -euo pipefail

if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi

# True when `$1 --version` reports CMake 3.26 or newer.
cmake_new_enough() {
  local v
  v=$("$1" --version 2>/dev/null | head -n 1 | awk '{print $3}') || return 1
  [ -n "$v" ] && [ "$(printf '3.26\n%s\n' "$v" | sort -V | head -n 1)" = "3.26" ]
}

need_apt=()
command -v cc >/dev/null 2>&1 || need_apt+=(gcc)
command -v python3 >/dev/null 2>&1 || need_apt+=(python3 python3-pip)
# The MPI build (`--features mpi`, tests/mpi.rs): Open MPI, and libclang for rsmpi's
# bindings to it.
for pkg in openmpi-bin libopenmpi-dev libclang-dev clang; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing ${need_apt[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

if ! cmake_new_enough cmake; then
  pip_cmake() {
    python3 -c 'import cmake, os; print(os.path.join(cmake.CMAKE_BIN_DIR, "cmake"))' 2>/dev/null
  }
  if ! { c=$(pip_cmake) && cmake_new_enough "$c"; }; then
    echo "setup: installing CMake >= 3.26 from PyPI (for the bundled HDF5 build)" >&2
    python3 -m pip install -q 'cmake>=3.26'
    c=$(pip_cmake)
  fi
  if [ "$(id -u)" -eq 0 ]; then bin=/usr/local/bin; else bin="$HOME/.local/bin"; mkdir -p "$bin"; fi
  ln -sf "$c" "$bin/cmake"
  hash -r
  cmake_new_enough cmake || { echo "setup: cmake on the PATH is still older than 3.26 ($bin/cmake -> $c); put $bin first on the PATH" >&2; exit 1; }
fi
command -v cargo >/dev/null 2>&1 || { echo "setup: cargo not found; install Rust (rustup) first" >&2; exit 1; }
