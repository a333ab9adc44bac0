#!/usr/bin/env bash
# Installs every Debian 12 package that SceneBot's build, tests and demo need.
# Idempotent: re-running it only refreshes the package lists.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git python3 ca-certificates clang-format
  # DDS: both vendors, their IDL compilers, ddsperf for the transport benchmark
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless
  cyclonedds-dev cyclonedds-tools
  # physics (Debian's mujoco CMake config names libqhull_r headers), math, formats, command line, logs
  libmujoco-dev libqhull-dev libeigen3-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev
  nlohmann-json3-dev libzip-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # two hosts in network namespaces (e2e.TwoHosts.*): ip netns and veth links; loss on a link by nft
  iproute2 nftables
  # libtorch is 11x slower on the reference BLAS (DESIGN.md): OpenBLAS must be the provider
  libopenblas-dev
  # the trainer's PPO (trainer/rl/ppo.cpp): libtorch 1.13, CPU
  libtorch-dev
  # state fusion's SE(3) poses (services/fusion), the odometry's point-cloud tools (services/odometry)
  libmrpt-dev libpcl-dev
  # offscreen rendering (EGL surfaceless) and PNG
  libegl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri libpng-dev
  # rollout videos (scenebot render): frames piped to ffmpeg's H.264 encoder
  ffmpeg
  # the evaluation report's test opens report.html in headless Chromium
  chromium
)

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
echo "setup: ${#packages[@]} packages present"
