#!/usr/bin/env bash
# Developer entry point: sets up what stairsense needs, then runs one job.
#
#   ./dev.sh demo        the main job on built-in data (stairsense demo --out out/demo)
#   ./dev.sh test [ARGS] run the whole test suite (ARGS go to pytest)
#
# Setup, each step only when needed: Debian packages (python3, python3-venv and the shared
# libraries Open3D loads, libusb-1.0-0 among them) via apt-get when running as root; a
# virtual environment in .venv; `pip install -e '.[sim,classic,learn,onnx,ros,realsense,foxglove,rerun,dev]'` into it, redone only when
# pyproject.toml changes (its hash is kept in .venv/.stairsense-install). Never installs torch.
set -euo pipefail
cd "$(dirname "$0")"

VENV=.venv
EXTRAS="sim,classic,learn,onnx,ros,realsense,foxglove,rerun,dev"
STAMP="$VENV/.stairsense-install"

say() { printf 'dev.sh: %s\n' "$*" >&2; }

# Shared libraries that the sim extra's Open3D wheel loads, and the Debian packages with them.
declare -A LIBRARY_PACKAGES=(
  [libusb-1.0.so.0]=libusb-1.0-0
  [libudev.so.1]=libudev1
  [libGL.so.1]=libgl1
  [libEGL.so.1]=libegl1
  [libX11.so.6]=libx11-6
  [libidn2.so.0]=libidn2-0
)

ldconfig_cache() {
  local ldconfig
  ldconfig=$(command -v ldconfig || echo /sbin/ldconfig)
  "$ldconfig" -p 2>/dev/null || true
}

missing_debian_packages() {
  local cache missing=()
  if ! command -v python3 >/dev/null 2>&1; then
    missing+=(python3 python3-venv)
  elif [ ! -x "$VENV/bin/python" ] && ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
    missing+=(python3-venv)
  fi
  cache=$(ldconfig_cache)
  for lib in "${!LIBRARY_PACKAGES[@]}"; do
    grep -qF "$lib " <<<"$cache" || missing+=("${LIBRARY_PACKAGES[$lib]}")
  done
  printf '%s\n' "${missing[@]}" | sort -u | grep -v '^$' || true
}

install_debian_packages() {
  local packages
  mapfile -t packages < <(missing_debian_packages)
  [ "${#packages[@]}" -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    say "missing Debian packages: ${packages[*]} (not root or no apt-get, so not installing them;"
    say "  the simulator's Open3D needs libusb-1.0-0 and friends to import)"
    return 0
  fi
  say "installing Debian packages: ${packages[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
}

setup_venv() {
  if [ ! -x "$VENV/bin/python" ]; then
    say "creating the virtual environment $VENV"
    python3 -m venv "$VENV"
  fi
  local want log
  want="$(sha256sum pyproject.toml | cut -d' ' -f1) extras=$EXTRAS"
  if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; then
    return 0
  fi
  say "installing stairsense[$EXTRAS] into $VENV (pip; takes a few minutes the first time)"
  log="$VENV/pip-install.log"
  if ! "$VENV/bin/python" -m pip install -q --disable-pip-version-check \
      -e ".[$EXTRAS]" >"$log" 2>&1; then
    cat "$log" >&2
    say "pip install failed (log: $log)"
    exit 1
  fi
  printf '%s\n' "$want" >"$STAMP"
}

usage() {
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//' >&2
}

main() {
  local command=${1:-}
  case "$command" in
    demo | test) shift ;;
    -h | --help | help) usage; return 0 ;;
    *) usage; return 2 ;;
  esac
  install_debian_packages
  setup_venv
  case "$command" in
    demo)
      "$VENV/bin/stairsense" demo --out out/demo
      ;;
    test)
      "$VENV/bin/python" -m pytest "$@"
      ;;
  esac
}

main "$@"
