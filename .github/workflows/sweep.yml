# A small parameter sweep split over a CI matrix: each shard job runs its rows and uploads its
# JSON; one job merges the shards into exactly the unsharded result and uploads the figure.
name: sweep

on:
  workflow_dispatch:
  push:
    paths: ["src/**", "assets/scenarios/**", "scripts/**", ".github/workflows/sweep.yml"]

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
      - run: cargo build --release
      # The same script a Slurm array task runs (docs/slurm/sweep.sbatch).
      - name: Sweep, shard ${{ matrix.shard }} of 4
        run: PATHREEL=target/release/pathreel scripts/sweep-shard.sh ${{ matrix.shard }} 4 out
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: out/shard-${{ matrix.shard }}.json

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
          path: out
      - run: cargo build --release
      - name: Merge
        run: PATHREEL=target/release/pathreel scripts/sweep-merge.sh out
      - uses: actions/upload-artifact@v4
        with:
          name: sweep
          path: out/sweep
