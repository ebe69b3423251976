#!/usr/bin/env bash
# Install the Debian packages that the GLES 1.1 oracle (tests/oracle/gles1.py)
# needs: Mesa's EGL + OpenGL ES 1.x with the software rasteriser (llvmpipe),
# reached headless through EGL's surfaceless platform.
#
#   libegl1          libEGL.so.1        (glvnd EGL loader)
#   libegl-mesa0     libEGL_mesa.so.0   (Mesa's EGL vendor, has the surfaceless platform)
#   libgles1         libGLESv1_CM.so.1  (glvnd GLES 1.x entry points)
#   libglapi-mesa    libglapi.so.0      (Mesa's GL dispatch, backs GLES 1.x)
#   libgbm1          libgbm.so.1        (needed by libEGL_mesa)
#   libgl1-mesa-dri  swrast_dri.so      (the llvmpipe/softpipe rasteriser itself)
#
# Idempotent: when every package is already installed (checked with
# dpkg-query) it does nothing and touches no network, so a second run is fast
# and works offline. Must run as root (CI does). Exits non-zero with a clear
# message when it cannot install.
set -euo pipefail

PACKAGES=(libegl1 libegl-mesa0 libgles1 libglapi-mesa libgbm1 libgl1-mesa-dri)

say() { printf 'install_oracle_deps: %s\n' "$*"; }
die() { printf 'install_oracle_deps: ERROR: %s\n' "$*" >&2; exit 1; }

is_installed() {
    # "install ok installed" is the only status that means the files are there.
    [ "$(dpkg-query -W -f='${db:Status-Abbrev}' "$1" 2>/dev/null)" = "ii " ]
}

command -v dpkg-query >/dev/null 2>&1 || die "dpkg-query not found: this script needs a Debian/Ubuntu machine"

missing=()
for p in "${PACKAGES[@]}"; do
    if is_installed "$p"; then
        say "ok       $p ($(dpkg-query -W -f='${Version}' "$p"))"
    else
        say "missing  $p"
        missing+=("$p")
    fi
done

if [ "${#missing[@]}" -eq 0 ]; then
    say "all oracle packages present; nothing to do"
    exit 0
fi

[ "$(id -u)" -eq 0 ] || die "packages missing (${missing[*]}) and not running as root: run 'sudo $0' or: apt-get install -y --no-install-recommends ${missing[*]}"
command -v apt-get >/dev/null 2>&1 || die "apt-get not found; install by hand: ${missing[*]}"

export DEBIAN_FRONTEND=noninteractive
say "running: apt-get update"
apt-get update -q || die "apt-get update failed (no network to the Debian mirror?); needed: ${missing[*]}"
say "running: apt-get install -y --no-install-recommends ${missing[*]}"
apt-get install -y -q --no-install-recommends "${missing[@]}" \
    || die "apt-get install failed for: ${missing[*]}"

still=()
for p in "${missing[@]}"; do
    is_installed "$p" || still+=("$p")
done
[ "${#still[@]}" -eq 0 ] || die "apt-get reported success but these are still not installed: ${still[*]}"
say "installed: ${missing[*]}"
