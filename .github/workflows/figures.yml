# Renders pathreel's figures and comparison clip on a stock Ubuntu runner, with the CPU renderer,
# and uploads them as artifacts. The same steps as the project's own .ci/run.
name: figures

on:
  push:
  pull_request:
  workflow_dispatch:

jobs:
  figures:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    env:
      NODEVICE_SELECT: "1"   # quiets Mesa's device-select layer on headless runners
    steps:
      - uses: actions/checkout@v4

      - name: Software renderer (Mesa lavapipe)
        run: |
          sudo apt-get update -qq
          # The report's browser test uses the runner's Google Chrome.
          sudo apt-get install -y -qq --no-install-recommends mesa-vulkan-drivers ffmpeg

      - name: Rust
        run: rustup toolchain install stable --profile minimal

      - name: Tests (snapshot tests included)
        run: cargo test --release

      - name: Figures and clip
        run: |
          cargo run --release -- doctor
          cargo run --release -- figures --out out/figures
          cargo run --release -- render --quiet --out out
          cargo run --release -- report --self-contained --out out/report

      - name: Report (open this first)
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: pathreel-report
          path: out/report/index.html

      - name: Upload
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: pathreel-output
          path: |
            out/figures/
            out/comparison.gif
            out/comparison.mp4
            tests/snapshots/**/*-actual.png
            tests/snapshots/**/*-diff.png
