#!/usr/bin/env bash
# Time and memory of learning long recordings (issue 13's bound: a 120 s recording learns in
# under 5 s within 200 MB). Generates recordings of a 6-lobed loop with a tool tilt and 0.3 mm
# noise (awk, seeded) and runs `rtlplan learn` on each under /usr/bin/time -v.
# Usage: bash scripts/learn-cost.sh [path/to/rtlplan]   (default target/debug/rtlplan)
# Prints one line per recording: samples, wall time, user CPU, max RSS.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/debug/rtlplan}"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT

# gen RATE_HZ SECONDS DEMOS OUT
gen() {
  awk -v rate="$1" -v secs="$2" -v demos="$3" 'BEGIN {
    srand(1); pi = atan2(0, -1)
    print "demo_index,t,x,y,z,vx,vy,vz,tau,qw,qx,qy,qz"
    for (d = 0; d < demos; d++) {
      T = (demos > 1) ? secs * (0.9 + 0.2 * rand()) : secs; ph = (demos > 1) ? 0.2 * rand() : 0
      n = int(T * rate)
      for (k = 0; k < n; k++) {
        t = k / rate; u = t / T + ph; th = 2 * pi * u; r = 0.1 + 0.03 * cos(6 * th)
        g1 = sqrt(-2 * log(1 - rand())) * cos(2 * pi * rand()); g2 = sqrt(-2 * log(1 - rand())) * cos(2 * pi * rand())
        a = 0.2 * sin(th)
        printf "%d,%.4f,%.6f,%.6f,%.6f,0,0,0,%.6f,%.6f,%.6f,0,0\n", d, t, 0.5 + r * cos(th) + 3e-4 * g1, 1.4 * r * sin(th) + 3e-4 * g2, 0.05 + 0.005 * sin(3 * th), u, -sin(a / 2), cos(a / 2)
      }
    }
  }' > "$4"
}

run() {
  local name="$1" csv="$2"
  /usr/bin/time -v "$bin" learn "$csv" --periodic --out "$dir/m.json" > "$dir/out" 2> "$dir/time"
  local samples wall user rss
  samples=$(($(wc -l < "$csv") - 1))
  wall=$(grep 'Elapsed (wall clock)' "$dir/time" | awk '{print $NF}')
  user=$(grep 'User time' "$dir/time" | awk '{print $NF}')
  rss=$(grep 'Maximum resident' "$dir/time" | awk '{print $NF}')
  echo "$name: $samples samples, wall $wall, user ${user} s, max RSS $((rss / 1024)) MB"
}

gen 100 120 1 "$dir/a.csv"; run "120 s at 100 Hz (the teach rate)" "$dir/a.csv"
gen 1000 120 1 "$dir/b.csv"; run "120 s at 1 kHz" "$dir/b.csv"
gen 100 120 32 "$dir/c.csv"; run "32 recordings of 108-132 s at 100 Hz" "$dir/c.csv"
gen 100 700 1 "$dir/d.csv"
if "$bin" learn "$dir/d.csv" --periodic --out "$dir/m.json" > /dev/null 2> "$dir/err"; then
  echo "700 s: learned (expected a bound error)"; exit 1
fi
echo "700 s at 100 Hz: $(tail -1 "$dir/err")"
