#!/usr/bin/env bash
# Peak memory of a CLI sweep streamed to CSV: the rows must not accumulate, so peak RSS
# stays constant in the number of points (target: < 100 MiB for 1,000,000 points).
#
# Usage: benches/memory/sweep_rss.sh [POINTS]
#
#   POINTS            points of the sweep (default $SWEEP_POINTS or 1000000); the sweep
#                     is payload mass × hook mass of the paper scenario, A × B = POINTS
#                     with A the largest divisor of POINTS not above its square root
#   JOBS=N            worker threads (default: all cores)
#   RSS_LIMIT_MIB=M   fail (exit 1) when peak RSS ≥ M MiB (default 100)
#   KEEP_CSV=1        keep the CSV (its path is printed) instead of deleting it
#   NO_BUILD=1        skip `cargo build --release -p dpcrane-cli`
#   CARGO_TARGET_DIR  where the CLI is built and looked for (default <repo>/target)
#
# Peak RSS comes from `/usr/bin/time -v` (the `time` package); without it, VmHWM is
# read from /proc/<pid>/status while the sweep runs. Prints peak RSS, wall time and
# points/s, and checks the CSV has a header plus one row per point.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
points="${1:-${SWEEP_POINTS:-1000000}}"
jobs="${JOBS:-$(nproc)}"
limit_mib="${RSS_LIMIT_MIB:-100}"
target="${CARGO_TARGET_DIR:-$root/target}"
bin="$target/release/dpcrane"

if ! [[ "$points" =~ ^[1-9][0-9]*$ ]]; then
    echo "sweep_rss: POINTS must be a positive integer, got '$points'" >&2
    exit 2
fi

if [[ "${NO_BUILD:-0}" != 1 ]]; then
    (cd "$root" && cargo build --release -p dpcrane-cli >&2)
fi
[[ -x "$bin" ]] || { echo "sweep_rss: no CLI binary at $bin" >&2; exit 2; }

# Two axes whose product is exactly POINTS.
a=$(awk -v n="$points" 'BEGIN { a = int(sqrt(n)); while (n % a) a--; print a }')
b=$((points / a))

work="$(mktemp -d "${TMPDIR:-/tmp}/sweep_rss.XXXXXX")"
csv="$work/sweep.csv"
cleanup() { [[ "${KEEP_CSV:-0}" == 1 ]] || rm -rf "$work"; }
trap cleanup EXIT

cmd=("$bin" sweep
    --vary "crane.payload_mass=0.5:10:$a"
    --vary "crane.hook_mass=1:20:$b"
    --out "$csv" --jobs "$jobs")

echo "sweep_rss: $points points ($a × $b), $jobs jobs, CSV $csv" >&2
start=$(date +%s.%N)
if [[ -x /usr/bin/time ]]; then
    /usr/bin/time -v -o "$work/time.txt" "${cmd[@]}" >"$work/stdout.txt" 2>"$work/stderr.txt" || {
        echo "sweep_rss: the sweep failed:" >&2
        cat "$work/stderr.txt" >&2
        exit 1
    }
    end=$(date +%s.%N)
    rss_kib=$(awk -F: '/Maximum resident set size/ { gsub(/ /, "", $2); print $2 }' "$work/time.txt")
    source_note="/usr/bin/time -v"
else
    "${cmd[@]}" >"$work/stdout.txt" 2>"$work/stderr.txt" &
    pid=$!
    rss_kib=0
    while kill -0 "$pid" 2>/dev/null; do
        hwm=$(awk '/^VmHWM:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
        [[ -n "$hwm" && "$hwm" -gt "$rss_kib" ]] && rss_kib=$hwm
        sleep 0.05
    done
    wait "$pid" || { echo "sweep_rss: the sweep failed:" >&2; cat "$work/stderr.txt" >&2; exit 1; }
    end=$(date +%s.%N)
    source_note="VmHWM polled every 50 ms (may miss a short final peak)"
fi

lines=$(wc -l <"$csv")
bytes=$(stat -c %s "$csv")
if [[ "$lines" -ne $((points + 1)) ]]; then
    echo "sweep_rss: the CSV has $lines lines, expected $((points + 1))" >&2
    exit 1
fi
ok_rows=$(awk -F, 'NR > 1 && $3 == "ok"' "$csv" | wc -l)

awk -v kib="$rss_kib" -v n="$points" -v t0="$start" -v t1="$end" -v lim="$limit_mib" \
    -v bytes="$bytes" -v ok="$ok_rows" -v src="$source_note" 'BEGIN {
    wall = t1 - t0
    mib = kib / 1024
    printf "points:        %d (%d ok)\n", n, ok
    printf "csv:           %.1f MiB\n", bytes / 1048576
    printf "wall time:     %.2f s\n", wall
    printf "throughput:    %.0f points/s\n", n / wall
    printf "peak RSS:      %.1f MiB (%d KiB, %s)\n", mib, kib, src
    printf "limit:         %d MiB -> %s\n", lim, (mib < lim ? "PASS" : "FAIL")
    exit (mib < lim ? 0 : 1)
}'
