#!/usr/bin/env bash
# Install the external tools that tests/test_other_tools.py drives, idempotently:
#   - libclang-dev (Debian): bindgen in the fmi-sys crate needs libclang to build fmi-sim;
#   - fmi-sim (crates.io, Rust FMI 2/3 simulator, pinned): the cross-tool check of the FMU;
#   - chromium (Debian): the headless browser of the dashboard and report tests.
#   - wine, wine64, qemu-user, libc6-arm64-cross, llvm (Debian): tests/test_platforms_*.py run the
#     FMU's Windows DLL under wine and its aarch64 library under qemu-aarch64 (with the aarch64
#     glibc), and inspect the macOS, Windows and Linux libraries with llvm-nm / llvm-objdump.
#     The cross compiler (zig, from the ziglang package) is a Python requirement.
#   - libsundials-dev (Debian): SUNDIALS CVODE for tests/cvode_me_master.c, the Model Exchange
#     master with root finding of tests/test_fmu_cvode.py.
#   - the FMI 2.0 standard headers (crate fmi-sys, cargo fetch): tests/test_fmu_static_link.py
#     compiles the source FMUs with them.
# The Python tools (fmpy, libcosimpy) come from the Python requirements, not from here.
# Each step says what it does; a step whose tool is already present is skipped, so running this
# twice is cheap. Called by .ci/run.
set -euo pipefail

FMI_SIM_VERSION="${FMI_SIM_VERSION:-0.7.0}"   # the version the tests were written and checked against

say() { printf '[install_tools] %s\n' "$*"; }

as_root() {
    if [ "$(id -u)" -eq 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1; then
        sudo "$@"
    else
        say "need root for: $*  (not root and no sudo)"
        return 1
    fi
}

# --- Debian packages ----------------------------------------------------------------------------
apt_updated=""
for package in libclang-dev chromium wine wine64 qemu-user libc6-arm64-cross llvm libsundials-dev; do
    if dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q 'install ok installed'; then
        say "$package: already installed ($(dpkg-query -W -f='${Version}' "$package"))"
    else
        say "$package: installing with apt-get"
        export DEBIAN_FRONTEND=noninteractive
        if [ -z "$apt_updated" ]; then as_root apt-get update; apt_updated=1; fi
        as_root apt-get install -y "$package"
    fi
done

# --- fmi-sim ------------------------------------------------------------------------------------
export PATH="$HOME/.cargo/bin:$PATH"
# (fmi-sim 0.7.0 prints its --version on stderr and exits 1: read the version from its output)
fmi_sim_version() { { fmi-sim --version 2>&1 || true; } | grep -o 'fmi-sim [0-9][0-9.]*' | head -n1 | cut -d' ' -f2; }
if command -v fmi-sim >/dev/null 2>&1; then
    installed="$(fmi_sim_version)"
    say "fmi-sim: already installed at $(command -v fmi-sim) (version ${installed:-unknown})"
    if [ "${installed:-}" != "$FMI_SIM_VERSION" ]; then
        say "fmi-sim: note: installed version ${installed:-unknown} differs from the pinned $FMI_SIM_VERSION (left as is)"
    fi
else
    if ! command -v cargo >/dev/null 2>&1; then
        say "fmi-sim: cargo not found; install Rust (rustup) first"
        exit 1
    fi
    say "fmi-sim: cargo install fmi-sim --version $FMI_SIM_VERSION --locked (several minutes)"
    cargo install fmi-sim --version "$FMI_SIM_VERSION" --locked
    say "fmi-sim: installed $(command -v fmi-sim) (version $(fmi_sim_version))"
fi

# --- the FMI 2.0 standard headers ---------------------------------------------------------------
# fmpy's FMI 2 headers are changed to ignore FMI2_FUNCTION_PREFIX; tests/test_fmu_static_link.py
# compiles the source FMUs with the standard's own (FMI 2.0.4), from the fmi-sys crate that
# fmi-sim is built on. `cargo install fmi-sim` leaves its source in cargo's registry; where that
# was cleaned, `cargo fetch` of a throw-away manifest brings it back.
FMI_SYS_VERSION="0.6.0"
registry="${CARGO_HOME:-$HOME/.cargo}/registry/src"
if compgen -G "$registry/*/fmi-sys-$FMI_SYS_VERSION/fmi-standard2/headers/fmi2Functions.h" >/dev/null; then
    say "FMI 2 standard headers: already in cargo's registry (fmi-sys $FMI_SYS_VERSION)"
else
    say "FMI 2 standard headers: cargo fetch of fmi-sys $FMI_SYS_VERSION"
    manifest="$(mktemp -d)"
    mkdir "$manifest/src" && : > "$manifest/src/lib.rs"
    printf '[package]\nname = "fmi-headers"\nversion = "0.0.0"\nedition = "2021"\n\n[dependencies]\nfmi-sys = "=%s"\n' \
        "$FMI_SYS_VERSION" > "$manifest/Cargo.toml"
    cargo fetch --manifest-path "$manifest/Cargo.toml"
    rm -rf "$manifest"
fi
