#!/usr/bin/env bash
# Installs every Debian 12 package vservo needs, non-interactively. Safe to run twice:
# packages already present are skipped, and apt-get is only called when something is missing.
#
#   scripts/install-deps.sh            build, test, plotting and report dependencies (GNU parallel,
#                                      Slurm and munge for the sweep tests of tests/cluster/): the report's
#                                      browser test (part of the test suite) needs Chromium, and
#                                      the report's bundle Node.js and npm (installed only when no
#                                      `node` is on PATH)
#   scripts/install-deps.sh --browser  the same (kept for older instructions)
#   scripts/install-deps.sh --visp     also ViSP 3.5 for the side-by-side benchmark
#
# Test data (real images nobody here made, docs/real-images.md): visp-images-data (ViSP's test
# sequences: a line, a moving 4-dot target, AprilTags with ground truth, a circle grid) and
# opencv-doc (OpenCV's sample chessboard views left01..14.jpg).
set -euo pipefail

want_browser=0
want_visp=0
for arg in "$@"; do
  case "$arg" in
    --browser) want_browser=1 ;;
    --visp) want_visp=1 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "install-deps.sh: unknown option '$arg' (try --help)" >&2; exit 2 ;;
  esac
done

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libopencv-dev coinor-libipopt-dev libyaml-cpp-dev nlohmann-json3-dev liburdfdom-dev
  libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  libmujoco-dev
  libapriltag-dev
  visp-images-data opencv-doc
  clang libclang-rt-14-dev valgrind
  python3 python3-numpy python3-matplotlib
  pybind11-dev python3-dev python3-pytest python3-hypothesis python3-yaml python3-pandas jupyter-nbconvert python3-ipykernel python3-nbformat
  chromium
  parallel slurm-wlm munge
)
# Node.js and npm build the report's bundle (npm ci in report/); a node already on PATH (e.g.
# a newer one from another source) is used as it is.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then packages+=(nodejs npm); fi
: "$want_browser"
if [ "$want_visp" = 1 ]; then packages+=(libvisp-dev); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    # A tool already provided outside apt (e.g. a preinstalled node/npm) satisfies the package.
    case "$p" in
      nodejs) command -v node >/dev/null 2>&1 && continue ;;
      npm) command -v npm >/dev/null 2>&1 && continue ;;
    esac
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
