# yaml-language-server: $schema=../docs/profile.schema.json
# Simulated user 1, an older adult without cognitive impairment: Yuan et al., Table II. Each row is the paper's row, none included.
name: unimpaired
cognition: unimpaired
description: Simulated user 1, an older adult without cognitive impairment
source: Yuan et al., A Simulated Experiment to Explore Robotic Dialogue Strategies for People with Dementia, Table II
responses:
  high:
    easy:      {relevant: 1.0, irrelevant: 0.0, none: 0.0}
    moderate:  {relevant: 1.0, irrelevant: 0.0, none: 0.0}
    difficult: {relevant: 1.0, irrelevant: 0.0, none: 0.0}
  medium:
    easy:      {relevant: 0.95, irrelevant: 0.0, none: 0.05}
    moderate:  {relevant: 0.92, irrelevant: 0.0, none: 0.08}
    difficult: {relevant: 0.9, irrelevant: 0.0, none: 0.1}
  low:
    easy:      {relevant: 0.9, irrelevant: 0.0, none: 0.1}
    moderate:  {relevant: 0.88, irrelevant: 0.0, none: 0.12}
    difficult: {relevant: 0.85, irrelevant: 0.0, none: 0.15}
