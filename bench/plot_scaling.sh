#!/usr/bin/env bash
# Runs bench/scaling_benchmark and plots the warm P-exp step's p50 against
# the scenarios and against the horizon, both backends, into
# OUT/step-scaling.png (and the figures into OUT/step-scaling.tsv).
# Usage: bench/plot_scaling.sh [OUT]   (default ./build/bench-figures)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$here/build/bench-figures}"
mkdir -p "$out"
"$here/build/bench/scaling_benchmark" --benchmark_format=json > "$out/step-scaling.json"
# sweep backend scenarios horizon p50_ms, e.g. "scenarios sqp 100 10 0.41"
jq -r '.benchmarks[] | (.name | capture("ScaledStep/(?<sweep>[a-z]+)_(?<backend>[a-z]+)/")) as $n
       | [$n.sweep, $n.backend, .scenarios, .horizon, .p50_ms] | @tsv' "$out/step-scaling.json" > "$out/step-scaling.tsv"
series() { awk -v s="$1" -v b="$2" -v c="$3" '$1 == s && $2 == b { print $c, $5 }' "$out/step-scaling.tsv"; }
series scenarios sqp 3 > "$out/scenarios-sqp.dat"
series scenarios ipopt 3 > "$out/scenarios-ipopt.dat"
series horizon sqp 4 > "$out/horizon-sqp.dat"
series horizon ipopt 4 > "$out/horizon-ipopt.dat"
gnuplot <<GNUPLOT
set terminal pngcairo size 1100,450
set output "$out/step-scaling.png"
set multiplot layout 1,2 title "P-exp controller step (scenario method), warm p50, one core"
set logscale y
set ylabel "step p50 (ms)"
set key top left
set xlabel "error scenarios (horizon 10)"
plot "$out/scenarios-sqp.dat" with linespoints title "SQP", "$out/scenarios-ipopt.dat" with linespoints title "Ipopt"
set xlabel "horizon (34 scenarios)"
plot "$out/horizon-sqp.dat" with linespoints title "SQP", "$out/horizon-ipopt.dat" with linespoints title "Ipopt"
unset multiplot
GNUPLOT
column -t "$out/step-scaling.tsv"
echo "plot: $out/step-scaling.png"
