# A hand-made fixture of a fitted profile (tests/test_uncertain.py, docs/data.md): the counts
# are 30 responses per cell drawn from the built-in moderate user (numpy default_rng(2)),
# the responses their posterior means (prior 0.5 per response), rounded; not pwdsim fit's output.
name: fitted-moderate
cognition: moderate
description: The moderate user as 30 responses a cell would show it
source: Counts drawn from the built-in moderate user (a test fixture)
responses:
  high:
    easy:      {relevant: 0.746, irrelevant: 0.175}
    moderate:  {relevant: 0.556, irrelevant: 0.333}
    difficult: {relevant: 0.524, irrelevant: 0.27}
  medium:
    easy:      {relevant: 0.651, irrelevant: 0.27}
    moderate:  {relevant: 0.429, irrelevant: 0.302}
    difficult: {relevant: 0.302, irrelevant: 0.143}
  low:
    easy:      {relevant: 0.333, irrelevant: 0.175}
    moderate:  {relevant: 0.175, irrelevant: 0.175}
    difficult: {relevant: 0.175, irrelevant: 0.111}
provenance:
  log: sessions.csv
  sha256: f16d05ec6b29248d2c61adb1e9263f78e4f7bace1b955014a2d17872cfe4064d
  date: 2026-12-16
  pwdsim: 0.0.0
  prior: 0.5                   # Dirichlet pseudo-count per response
  counts:
    high:
      easy:      {relevant: 23, irrelevant: 5, none: 2}
      moderate:  {relevant: 17, irrelevant: 10, none: 3}
      difficult: {relevant: 16, irrelevant: 8, none: 6}
    medium:
      easy:      {relevant: 20, irrelevant: 8, none: 2}
      moderate:  {relevant: 13, irrelevant: 9, none: 8}
      difficult: {relevant: 9, irrelevant: 4, none: 17}
    low:
      easy:      {relevant: 10, irrelevant: 5, none: 15}
      moderate:  {relevant: 5, irrelevant: 5, none: 20}
      difficult: {relevant: 5, irrelevant: 3, none: 22}
