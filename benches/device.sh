#!/usr/bin/env bash
# The device figure in one command, for the day a machine with a real GPU is lent: the default
# sweep, the default sensitivity study and `verify --n 100000` on the GPU path, and one table
# (adapter, scenarios/s, wall time, verify's worst differences) in OUT/device.md and on stdout.
# Sized to finish within four minutes on a data-centre GPU once built (the build comes first).
#
#   benches/device.sh [--out DIR] [--accept-cpu-adapter]
#                     [--sweep-n N] [--sensitivity-n N] [--verify-n N]
#
# Exits non-zero if any part fails, and (exit 3) if the only adapters are CPU devices (lavapipe)
# unless --accept-cpu-adapter: a CPU device's figure is not a GPU's. CRASHSWEEP_BIN names a
# built binary (else `cargo build --release` builds one). tests/device_script.rs runs it at CI
# size on lavapipe.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$root/out/device"
accept_cpu=0
sweep_n=100000
sensitivity_n=4096
verify_n=100000
while [ $# -gt 0 ]; do
    case "$1" in
        --out) out="$2"; shift 2 ;;
        --accept-cpu-adapter) accept_cpu=1; shift ;;
        --sweep-n) sweep_n="$2"; shift 2 ;;
        --sensitivity-n) sensitivity_n="$2"; shift 2 ;;
        --verify-n) verify_n="$2"; shift 2 ;;
        -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
        *) echo "device.sh: unknown argument \`$1\` (see --help)" >&2; exit 2 ;;
    esac
done

bin="${CRASHSWEEP_BIN:-}"
if [ -z "$bin" ]; then
    (cd "$root" && cargo build --release --bin crashsweep)
    bin="$root/target/release/crashsweep"
fi

# The adapters: any that is not a CPU device?
devices="$("$bin" devices)"
echo "$devices"
if ! echo "$devices" | grep -q "type " ; then
    echo "device.sh: no adapter at all" >&2
    exit 3
fi
if ! echo "$devices" | grep "type " | grep -vq "type Cpu"; then
    if [ "$accept_cpu" != 1 ]; then
        echo "device.sh: only CPU devices (software rasterisers) found; --accept-cpu-adapter runs on one anyway" >&2
        exit 3
    fi
fi

mkdir -p "$out"
work="$(mktemp -d "$out/.configs.XXXXXX")"
trap 'rm -rf "$work"' EXIT
# The shipped configs at the asked sizes, their base paths made absolute.
sed -e "s|^n = [0-9]*|n = $sweep_n|" -e "s|^base = \"paper.toml\"|base = \"$root/configs/paper.toml\"|" \
    "$root/configs/sweep_default.toml" > "$work/sweep.toml"
sed -e "s|^n = [0-9]*|n = $sensitivity_n|" -e "s|^base = \"paper.toml\"|base = \"$root/configs/paper.toml\"|" \
    "$root/configs/sensitivity_default.toml" > "$work/sensitivity.toml"

failed=0
rows=()
# part, command...: run it, keep its log; sets `rc` and `wall` (seconds).
run_part() {
    local part="$1"; shift
    local t0 t1
    rc=0
    t0=$(date +%s.%N)
    "$@" > "$out/$part.log" 2>&1 || rc=$?
    t1=$(date +%s.%N)
    wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
    echo "$part: exit $rc, ${wall} s (log: $out/$part.log)"
    if [ "$rc" != 0 ]; then failed=1; fi
}

manifest_field() {
    python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); print(m.get(sys.argv[2], ""))' "$1" "$2" 2>/dev/null || true
}

run_part sweep "$bin" sweep "$work/sweep.toml" --out "$out/sweep" --backend gpu --force
adapter="$(manifest_field "$out/sweep/manifest.json" adapter)"
rate="$(manifest_field "$out/sweep/manifest.json" scenarios_per_s)"
rows+=("| sweep (configs/sweep_default.toml, N = $sweep_n) | $adapter | $sweep_n | $wall | ${rate%.*} | exit $rc |")

run_part sensitivity "$bin" sensitivity "$work/sensitivity.toml" --out "$out/sensitivity" --backend gpu --force
runs="$(manifest_field "$out/sensitivity/manifest.json" runs)"
rate="$(manifest_field "$out/sensitivity/manifest.json" runs_per_s)"
rows+=("| sensitivity (configs/sensitivity_default.toml, N = $sensitivity_n) | $adapter | $runs | $wall | ${rate%.*} | exit $rc |")

run_part verify "$bin" verify --n "$verify_n" --backend gpu
rate=$(awk -v n="$verify_n" -v w="$wall" 'BEGIN { if (w > 0) printf "%.0f", n / w }')
verdict="$(grep -E '^verify' "$out/verify.log" | tail -1 || true)"
rows+=("| verify --n $verify_n (GPU f32 against CPU f64, both timed) | $adapter | $verify_n | $wall | $rate | exit $rc: ${verdict:-no verdict} |")

{
    echo "# crashsweep on a device"
    echo
    echo "$(date -u +%Y-%m-%dT%H:%M:%SZ), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) CPUs"
    echo
    echo "| part | adapter | scenarios | wall s | scenarios/s | result |"
    echo "|---|---|---|---|---|---|"
    printf '%s\n' "${rows[@]}"
    echo
    echo "verify's worst differences (GPU against CPU):"
    echo
    echo '```'
    grep -E "worst|max|p99|FAIL|fail" "$out/verify.log" | head -40 || true
    echo '```'
} > "$out/device.md"
cat "$out/device.md"
exit "$failed"
