#!/usr/bin/env bash
# Proves that fcm-runtime is `no_std` and that its generated code has no panic path.
#
#   1. builds fcm-runtime (and its `nalgebra` feature) for thumbv7em-none-eabihf: a target
#      without `std`, so any std dependency fails with E0463;
#   2. builds fcm-runtime/no-std-check in release for thumbv7em-none-eabihf and
#      thumbv7m-none-eabi: a `#![no_std] #![no_main]` binary calling every generated
#      function in f32 and f64, whose panic handler calls an undefined symbol, so the link
#      fails naming `fcm_generated_code_reached_a_panic` if any panic path survives.
#
# If the thumb targets cannot be installed (or FCM_NOSTD_FORCE_HOST=1), it falls back to a
# host build of the same check crate linked with `-nostdlib` (no libc, no start files).
# That still proves the absence of panic paths, and less directly `no_std`: std exists for
# the host, so a std dependency shows up as E0152 (std's `panic_impl` next to the check
# crate's) or as undefined libc symbols at link time, rather than as E0463.
#
# Environment: FCM_NOSTD_FORCE_HOST=1 forces the fallback; FCM_NOSTD_TARGET_DIR overrides
# the target directory (default: <repo>/target/no-std-check).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CHECK_DIR="$ROOT/fcm-runtime/no-std-check"
export CARGO_TARGET_DIR="${FCM_NOSTD_TARGET_DIR:-$ROOT/target/no-std-check}"
THUMB_TARGETS=(thumbv7em-none-eabihf thumbv7m-none-eabi)
PANIC_SYMBOL=fcm_generated_code_reached_a_panic
START=$SECONDS

step() { printf '==> no_std check: %s\n' "$*"; }
fail() { printf 'no_std check: FAILED: %s\n' "$*" >&2; exit 1; }

LOG="$(mktemp)"
trap 'rm -f "$LOG"' EXIT

# run DESCRIPTION CMD...: runs CMD, showing its output; on failure explains the panic proof.
run() {
    local what="$1"
    shift
    if ! "$@" 2>&1 | tee "$LOG"; then
        if grep -Eq "undefined (symbol: |reference to .)$PANIC_SYMBOL" "$LOG"; then
            fail "$what: a panic path survived optimisation (undefined symbol $PANIC_SYMBOL)"
        fi
        fail "$what"
    fi
}

elf_size() {
    if command -v size >/dev/null 2>&1; then
        size -A "$1" | awk '$1 ~ /^\.(text|rodata|data|bss)$/ { printf "%s %s B, ", $1, $2 }
                            $1 == "Total" { printf "total %s B", $2 }'
    else
        printf '%s B (file)' "$(wc -c <"$1")"
    fi
}

mode=thumb
if [[ "${FCM_NOSTD_FORCE_HOST:-0}" == 1 ]]; then
    step "FCM_NOSTD_FORCE_HOST=1: using the host -nostdlib fallback"
    mode=host
elif ! command -v rustup >/dev/null 2>&1; then
    step "rustup not found: using the host -nostdlib fallback"
    mode=host
else
    step "rustup target add ${THUMB_TARGETS[*]}"
    if ! rustup target add "${THUMB_TARGETS[@]}"; then
        step "could not add the thumb targets: using the host -nostdlib fallback"
        mode=host
    fi
fi

if [[ "$mode" == thumb ]]; then
    for features in "" nalgebra; do
        label="fcm-runtime${features:+ --features $features} for thumbv7em-none-eabihf"
        step "cargo build -p $label"
        (cd "$ROOT" && run "build $label" \
            cargo build -p fcm-runtime ${features:+--features "$features"} \
            --target thumbv7em-none-eabihf)
    done
    for target in "${THUMB_TARGETS[@]}"; do
        step "cargo build --release fcm-no-std-check for $target (no_std + no panic path)"
        (cd "$CHECK_DIR" && run "fcm-no-std-check for $target" \
            cargo build --release --target "$target")
        bin="$CARGO_TARGET_DIR/$target/release/fcm-no-std-check"
        [[ -f "$bin" ]] || fail "no binary at $bin"
        step "$target ELF: $(elf_size "$bin")"
    done
else
    host="$(rustc -vV | sed -n 's/^host: //p')"
    [[ -n "$host" ]] || fail "cannot tell the host triple from rustc -vV"
    step "cargo build --release fcm-no-std-check for $host with -nostdlib (fallback: no libc, no panic path)"
    # An explicit --target keeps these flags away from the build script (which needs std).
    (cd "$CHECK_DIR" && RUSTFLAGS="-C relocation-model=static -C link-arg=-nostartfiles -C link-arg=-nostdlib -C link-arg=-static" \
        run "fcm-no-std-check for $host (-nostdlib)" cargo build --release --target "$host")
    bin="$CARGO_TARGET_DIR/$host/release/fcm-no-std-check"
    [[ -f "$bin" ]] || fail "no binary at $bin"
    step "$host ELF: $(elf_size "$bin")"
    step "note: fallback only; the thumb builds (E0463 on any std dependency) did not run"
fi

echo "no_std check: OK ($mode, $((SECONDS - START)) s)"
