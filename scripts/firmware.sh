#!/usr/bin/env bash
# Builds the firmware example (examples/cortex-m3), runs it in QEMU and prints its report:
# the paper's SMC experiment with the water jet, 10 s at 10 kHz, closed on the chip in f32,
# with its cost (instructions per phase of a control period, stack) and its flash/RAM.
#
#   scripts/firmware.sh                              # Cortex-M3 (mps2-an385) and Cortex-M4F (mps2-an386)
#   scripts/firmware.sh --target thumbv7m-none-eabi  # one target (tests/firmware.rs does this)
#   scripts/firmware.sh --short                      # 1 s of the experiment instead of 10 s
#   scripts/firmware.sh --libgcc-float               # soft-float from arm-none-eabi-gcc's libgcc
#                                                    # (apt-get install gcc-arm-none-eabi)
#
# Needs qemu-system-arm (apt-get install -y qemu-system-arm) and the thumb targets (added
# with rustup if missing). Environment: FCM_FW_TARGET_DIR overrides the firmware's target
# directory (default: examples/cortex-m3/target); FCM_FW_TIMEOUT the QEMU timeout (600 s).
#
# Instruction counts: QEMU runs with `-icount shift=0` (1 instruction = 1 ns of virtual
# time) and the firmware reads SysTick (25 MHz here, so 1 tick = 40 instructions; the
# firmware calibrates this on a loop of known length and prints it). They are instructions,
# not cycles: at 120 MHz, microseconds = instructions / 120 at 1 cycle per instruction.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FW_DIR="$ROOT/examples/cortex-m3"
export CARGO_TARGET_DIR="${FCM_FW_TARGET_DIR:-$FW_DIR/target}"
TIMEOUT="${FCM_FW_TIMEOUT:-600}"
# The firmware's link flags come from examples/cortex-m3/.cargo/config.toml; a RUSTFLAGS
# from the caller (or from an outer cargo) would replace them.
unset RUSTFLAGS CARGO_ENCODED_RUSTFLAGS CARGO_BUILD_TARGET CARGO_BUILD_RUSTFLAGS

targets=()
feature_list=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --target) targets+=("$2"); shift 2 ;;
        --short) feature_list+=(short); shift ;;
        --libgcc-float) feature_list+=(libgcc-float); shift ;;
        -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
        *) echo "firmware.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done
[[ ${#targets[@]} -gt 0 ]] || targets=(thumbv7m-none-eabi thumbv7em-none-eabihf)
features=()
if [[ ${#feature_list[@]} -gt 0 ]]; then
    features=(--features "$(IFS=,; echo "${feature_list[*]}")")
fi

step() { printf '==> firmware: %s\n' "$*"; }
fail() { printf 'firmware: FAILED: %s\n' "$*" >&2; exit 1; }

command -v qemu-system-arm >/dev/null || fail "qemu-system-arm not found (apt-get install -y qemu-system-arm)"
if command -v rustup >/dev/null; then
    installed="$(rustup target list --installed)"
    for t in "${targets[@]}"; do
        grep -qx "$t" <<<"$installed" || { step "rustup target add $t"; rustup target add "$t"; }
    done
fi

SIZE="$(command -v size || command -v llvm-size || true)"
NM="$(command -v nm || command -v llvm-nm || true)"

# flash_report ELF: sections, and flash by origin from the symbol table.
flash_report() {
    local elf="$1"
    [[ -n "$SIZE" ]] && "$SIZE" -A "$elf" | awk '$1 ~ /^\.(vector_table|text|rodata|data|bss|uninit)$/ { printf "    %-14s %7d B\n", $1, $2 }'
    [[ -n "$NM" ]] || return 0
    # one row per address (aliases such as __aeabi_fadd = __addsf3 counted once)
    "$NM" -S -C -t d --size-sort "$elf" | awk '
        $3 ~ /^[tTrR]$/ {
            addr = $1; size = $2 + 0; name = $0; sub(/^[^ ]+ [^ ]+ [^ ]+ /, "", name)
            if (addr in seen) next; seen[addr] = 1
            if (name ~ /one_smc|fcm_runtime::control::([Ss]mc|sat)|fcm_runtime::model::|fcm_runtime::trig::/) cat = "model + SMC + sin_cos (fcm-runtime)"
            else if (name ~ /fcm_runtime::|one_plant_step|one_control_step|experiment::/) cat = "plant, trajectory, jet (fcm-runtime)"
            else if (name ~ /^libm::/) cat = "libm (sqrtf; sincosf, rem_pio2f for |x| >= 64)"
            else if (name ~ /compiler_builtins::float|__aeabi_[fd]|[sd]f[23]$|^__(fix|float|extend|trunc)/) cat = "soft-float (compiler-builtins; libgcc with --libgcc-float)"
            else if (name ~ /^core::fmt|^core::num|^<.* as core::fmt|^<core::fmt|cortex_m_semihosting|Lanon|^core::/) cat = "report: fmt + semihosting"
            else cat = "firmware main, runtime, memcpy, other"
            bytes[cat] += size
        }
        END { for (c in bytes) printf "    %-48s %7d B\n", c, bytes[c] }' | sort -t: -k1,1
}

status=0
for target in "${targets[@]}"; do
    case "$target" in
        thumbv7m-none-eabi) qemu=(-cpu cortex-m3 -machine mps2-an385) ;;
        thumbv7em-none-eabihf) qemu=(-cpu cortex-m4 -machine mps2-an386) ;;
        *) fail "unsupported target $target" ;;
    esac
    step "cargo build --release --target $target ${features[*]:-} (in examples/cortex-m3)"
    (cd "$FW_DIR" && cargo build --release --target "$target" "${features[@]}")
    elf="$CARGO_TARGET_DIR/$target/release/fcm-firmware-cortex-m3"
    [[ -f "$elf" ]] || fail "no ELF at $elf"
    step "$target flash and RAM ($elf)"
    flash_report "$elf"
    step "qemu-system-arm ${qemu[*]} -icount shift=0 -kernel $(basename "$elf")"
    start=$SECONDS
    if ! timeout "$TIMEOUT" qemu-system-arm "${qemu[@]}" -nographic \
        -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf"; then
        echo "firmware: $target: QEMU run failed or timed out" >&2
        status=1
    fi
    step "$target: QEMU took $((SECONDS - start)) s"
done
exit $status
