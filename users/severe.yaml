# yaml-language-server: $schema=../docs/profile.schema.json
# Simulated user 4, severe dementia: Yuan et al., Table V. Each row is the paper's row, none included.
name: severe
cognition: severe
description: Simulated user 4, severe dementia
source: Yuan et al., A Simulated Experiment to Explore Robotic Dialogue Strategies for People with Dementia, Table V
responses:
  high:
    easy:      {relevant: 0.04, irrelevant: 0.08, none: 0.88}
    moderate:  {relevant: 0.02, irrelevant: 0.08, none: 0.9}
    difficult: {relevant: 0.01, irrelevant: 0.04, none: 0.95}
  medium:
    easy:      {relevant: 0.02, irrelevant: 0.05, none: 0.93}
    moderate:  {relevant: 0.01, irrelevant: 0.04, none: 0.95}
    difficult: {relevant: 0.005, irrelevant: 0.02, none: 0.975}
  low:
    easy:      {relevant: 0.01, irrelevant: 0.04, none: 0.95}
    moderate:  {relevant: 0.0, irrelevant: 0.02, none: 0.98}
    difficult: {relevant: 0.0, irrelevant: 0.01, none: 0.99}
