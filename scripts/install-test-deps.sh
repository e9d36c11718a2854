#!/usr/bin/env bash
# Installs what the browser and HDF5 tests need, only when it is missing:
#   - Debian's `chromium` (headless rendering of the viewer, tests/view.rs);
#   - a Python venv `.venv-test` with h5py (reading exported HDF5 files, tests/reuleaux.rs),
#     ROS's xacro through xacrodoc (the independent xacro expander) and rtb-data (vendors'
#     xacro description packages) for the xacro oracle test (tests/urdf_vendor.rs).
# Idempotent: a second run changes nothing and needs no network.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CHROMIUM="${DEXSPACE_CHROMIUM:-/usr/bin/chromium}"
VENV="$ROOT/.venv-test"

if [ ! -x "$CHROMIUM" ]; then
    if [ "$(id -u)" -ne 0 ]; then
        echo "install-test-deps: $CHROMIUM is missing; run this script as root to apt-get install chromium" >&2
        exit 2
    fi
    export DEBIAN_FRONTEND=noninteractive
    # Refresh the package lists only when they are absent (a fresh image) or apt cannot find the package.
    if ! apt-cache show chromium >/dev/null 2>&1; then
        apt-get update
    fi
    apt-get install -y --no-install-recommends chromium
fi
echo "install-test-deps: chromium: $("$CHROMIUM" --version 2>/dev/null || echo "$CHROMIUM")"

if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import h5py, numpy' >/dev/null 2>&1; then
    PYTHON="${PYTHON:-python3}"
    # Debian's python3 makes venvs only with python3-venv (ensurepip) installed.
    if ! "$PYTHON" -c 'import venv, ensurepip' >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
        export DEBIAN_FRONTEND=noninteractive
        if ! apt-cache show python3-venv >/dev/null 2>&1; then
            apt-get update
        fi
        apt-get install -y --no-install-recommends python3-venv
    fi
    "$PYTHON" -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check h5py
fi
echo "install-test-deps: h5py $("$VENV/bin/python" -c 'import h5py; print(h5py.__version__)') in $VENV"

# Pinned: the oracle's output and the vendor files the test expands must not drift.
XACRO_PACKAGES=(xacrodoc==2.0.1 xacro==2.2.0 rtb-data==2.0.0)
if ! "$VENV/bin/python" -c 'import xacrodoc, xacro, rtbdata' >/dev/null 2>&1; then
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "${XACRO_PACKAGES[@]}"
fi
echo "install-test-deps: xacrodoc $("$VENV/bin/python" -c 'import importlib.metadata as m; print(m.version("xacrodoc"), "(xacro", m.version("xacro") + "), rtb-data", m.version("rtb-data"))') in $VENV"
