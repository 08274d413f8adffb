#!/usr/bin/env bash
# Compiles (does not run) every fuzz target.
#
#   fuzz/build.sh          cargo fuzz build: instrumented, AddressSanitizer, debug assertions,
#                          as fuzz/run.sh uses them. Installs cargo-fuzz if absent.
#   fuzz/build.sh --plain  plain `cargo build` of the fuzz crate: every target compiles and
#                          links against libFuzzer, without instrumentation. What CI runs:
#                          it reuses the main build's artifacts when CARGO_TARGET_DIR (or
#                          the default target/) is shared, so it takes about 35 s after the
#                          main build, against about 6 min for the instrumented build from
#                          scratch on two cores (13 min on a busy machine) plus about 70 s to
#                          install cargo-fuzz.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

case "${1:-}" in
--plain)
    # The main workspace's target dir, so the rigd library and its dependencies are shared.
    export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
    # Not --locked: fuzz/Cargo.lock keeps its versions, but a dependency newly added to rigd
    # must not fail CI here before someone refreshes this second lock file.
    exec cargo build --manifest-path fuzz/Cargo.toml --bins
    ;;
"") ;;
*)
    echo "usage: fuzz/build.sh [--plain]" >&2
    exit 2
    ;;
esac

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "== installing cargo-fuzz"
    cargo install cargo-fuzz --locked
fi
# cargo-fuzz passes -Z flags (sanitizer, coverage); stable rustc takes them with this.
export RUSTC_BOOTSTRAP=1
cd fuzz
exec cargo fuzz build
