#!/usr/bin/env bash
# Fuzz one of servolab's parsers for SECONDS seconds with cargo-fuzz (libFuzzer, one process).
#
#   scripts/fuzz.sh SECONDS [TARGET]     TARGET: read_mat (default), read_csv, read_m_file or
#                                        read_config
#
# Needs the nightly toolchain and cargo-fuzz (cargo install cargo-fuzz@0.13.2 --locked).
# The seed corpus is the committed fixtures (crates/servolab/tests/fixtures, fuzz/seeds and the
# example configuration); new inputs go to
# fuzz/corpus/TARGET (not committed), crashes to fuzz/artifacts/TARGET. Turn every crash into a
# regression test (crates/servolab/tests/mat_robustness.rs) before fixing it.
set -euo pipefail

seconds=${1:?usage: scripts/fuzz.sh SECONDS [read_mat|read_csv|read_m_file|read_config]}
target=${2:-read_mat}
root=$(cd "$(dirname "$0")/.." && pwd)
fixtures=$root/crates/servolab/tests/fixtures

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "cargo-fuzz is missing: cargo install cargo-fuzz@0.13.2 --locked" >&2
    exit 1
fi

corpus=$root/fuzz/corpus/$target
mkdir -p "$corpus"
case $target in
    read_mat) cp "$fixtures"/*.mat "$corpus"/ ;;
    read_csv) cp "$fixtures"/*.csv "$corpus"/ ;;
    read_m_file) cp "$root"/fuzz/seeds/read_m_file/*.m "$corpus"/ ;;
    read_config) cp "$root"/servolab.example.toml "$corpus"/ ;;
    *) echo "unknown target '$target'; use read_mat, read_csv, read_m_file or read_config" >&2
       exit 1 ;;
esac

cd "$root/fuzz"
exec cargo +nightly fuzz run "$target" "$corpus" -- \
    -max_total_time="$seconds" -max_len=65536 -print_final_stats=1
