# yaml-language-server: $schema=../docs/profile.schema.json
# Simulated user 3, moderate dementia: Yuan et al., Table IV. Each row is the paper's row, none included.
name: moderate
cognition: moderate
description: Simulated user 3, moderate dementia
source: Yuan et al., A Simulated Experiment to Explore Robotic Dialogue Strategies for People with Dementia, Table IV
responses:
  high:
    easy:      {relevant: 0.7, irrelevant: 0.2, none: 0.1}
    moderate:  {relevant: 0.63, irrelevant: 0.22, none: 0.15}
    difficult: {relevant: 0.5, irrelevant: 0.23, none: 0.27}
  medium:
    easy:      {relevant: 0.6, irrelevant: 0.21, none: 0.19}
    moderate:  {relevant: 0.5, irrelevant: 0.25, none: 0.25}
    difficult: {relevant: 0.3, irrelevant: 0.2, none: 0.5}
  low:
    easy:      {relevant: 0.35, irrelevant: 0.15, none: 0.5}
    moderate:  {relevant: 0.2, irrelevant: 0.13, none: 0.67}
    difficult: {relevant: 0.08, irrelevant: 0.1, none: 0.82}
