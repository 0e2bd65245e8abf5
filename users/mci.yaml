# yaml-language-server: $schema=../docs/profile.schema.json
# Simulated user 2, mild cognitive impairment: Yuan et al., Table III. Each row is the paper's row, none included.
name: mci
cognition: mci
description: Simulated user 2, mild cognitive impairment
source: Yuan et al., A Simulated Experiment to Explore Robotic Dialogue Strategies for People with Dementia, Table III
responses:
  high:
    easy:      {relevant: 0.9, irrelevant: 0.1, none: 0.0}
    moderate:  {relevant: 0.86, irrelevant: 0.14, none: 0.0}
    difficult: {relevant: 0.82, irrelevant: 0.18, none: 0.0}
  medium:
    easy:      {relevant: 0.83, irrelevant: 0.11, none: 0.06}
    moderate:  {relevant: 0.75, irrelevant: 0.15, none: 0.1}
    difficult: {relevant: 0.68, irrelevant: 0.2, none: 0.12}
  low:
    easy:      {relevant: 0.75, irrelevant: 0.14, none: 0.11}
    moderate:  {relevant: 0.65, irrelevant: 0.16, none: 0.19}
    difficult: {relevant: 0.5, irrelevant: 0.18, none: 0.32}
