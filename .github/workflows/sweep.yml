# A small parameter sweep split over a CI matrix: each shard job runs its rows and uploads its
# JSON; one job merges the shards into exactly the unsharded result and uploads the figure.
name: sweep

on:
  workflow_dispatch:
  push:
    paths: ["src/**", "assets/scenarios/**", ".github/workflows/sweep.yml"]

env:
  SWEEP: >-
    --robot ideal,husky --mode closed
    --vary control.k_omega=1:5:1 --vary control.r_switch_m=0.2,0.5

jobs:
  shard:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    strategy:
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - run: rustup toolchain install stable --profile minimal
      - name: Sweep, shard ${{ matrix.shard }} of 4
        run: cargo run --release -- sweep $SWEEP --shard ${{ matrix.shard }}/4 --json > shard-${{ matrix.shard }}.json
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: shard-${{ matrix.shard }}.json

  merge:
    needs: shard
    runs-on: ubuntu-latest
    timeout-minutes: 30
    steps:
      - uses: actions/checkout@v4
      - run: rustup toolchain install stable --profile minimal
      - uses: actions/download-artifact@v4
        with:
          pattern: shard-*
          merge-multiple: true
      - name: Merge
        run: cargo run --release -- merge shard-*.json --out out/sweep
      - uses: actions/upload-artifact@v4
        with:
          name: sweep
          path: out/sweep
