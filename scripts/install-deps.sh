#!/usr/bin/env bash
# Installs what building and testing m3 needs on Debian 12, as root: MuJoCo 2.2 (headers and
# library), libclang for bindgen, Mesa's OSMesa and EGL for headless rendering, a C compiler,
# Open MPI (for the `mpi` feature: DD-PPO and sharded evaluation), Python with venv (the Python
# package, python/); and a Rust toolchain through rustup where cargo is missing. Installs only what is missing.
set -euo pipefail

packages=(
  libmujoco-dev       # MuJoCo 2.2.2: mujoco.h and libmujoco.so
  libclang-dev        # bindgen parses mujoco.h with libclang
  libosmesa6-dev      # OSMesa: the default headless GL (MUJOCO_GL=osmesa)
  libegl-dev          # EGL (MUJOCO_GL=egl)
  libegl-mesa0        # Mesa's EGL driver, with the surfaceless platform
  libgl1-mesa-dri     # llvmpipe, Mesa's software rasteriser
  build-essential     # cc for the C guard around MuJoCo's error handler
  libopenmpi-dev      # the mpi feature: Open MPI's headers and library
  openmpi-bin         # mpirun
  python3-venv        # python3 -m venv: the Python package's environment (docs/python.md)
  pkg-config
  ca-certificates
  curl
)

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "installing Rust (rustup, stable) into /usr/local"
  export RUSTUP_HOME=/usr/local/rustup CARGO_HOME=/usr/local/cargo
  curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal --no-modify-path
  ln -sf /usr/local/cargo/bin/* /usr/local/bin/
fi
