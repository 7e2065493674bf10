#!/usr/bin/env bash
# Derives the benchmark variants of the flagship spec: the same problems at other horizons N.
# The schema line's relative path gains a `../`, as the variants live one folder deeper.
# Run from the repository root; CI checks that the committed variants are up to date.
set -euo pipefail
for n in 10 20 80; do
  sed -e '1s|\$schema=\.\./docs/|$schema=../../docs/|' \
      -e "s/^name: ship_landing$/name: ship_landing_n$n/" \
      -e "s/^    horizon: 40$/    horizon: $n/" \
      specs/ship_landing.yaml > "benches/specs/ship_landing_n$n.yaml"
done
