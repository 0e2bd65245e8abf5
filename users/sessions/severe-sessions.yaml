# yaml-language-server: $schema=../../docs/profile.schema.json
# Simulated user 4, severe dementia, in sessions of 20 turns. The responses are the paper's
# (users/severe.yaml); the dynamics are illustrative, not measured, and the same for
# the four users: follow-ups tire, rest (no follow-up) restores.
name: severe-sessions
cognition: severe
description: Simulated user 4, severe dementia, in 20-turn sessions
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
dynamics:
  source: illustrative, not measured (pwdsim docs/sessions.md)
  turns: 20
  start: {high: 0.5, medium: 0.3, low: 0.2}
  engagement:
    # After each turn, the next engagement given this one and what happened.
    high:
      no_follow_up: {high: 0.9, medium: 0.1}
      relevant:
        easy:      {high: 0.85, medium: 0.15}
        moderate:  {high: 0.75, medium: 0.25}
        difficult: {high: 0.6, medium: 0.3, low: 0.1}
      irrelevant: {high: 0.5, medium: 0.4, low: 0.1}
      none:       {high: 0.3, medium: 0.4, low: 0.3}
    medium:
      no_follow_up: {high: 0.3, medium: 0.6, low: 0.1}
      relevant:
        easy:      {high: 0.3, medium: 0.6, low: 0.1}
        moderate:  {high: 0.25, medium: 0.6, low: 0.15}
        difficult: {high: 0.15, medium: 0.55, low: 0.3}
      irrelevant: {high: 0.1, medium: 0.5, low: 0.4}
      none:       {medium: 0.4, low: 0.6}
    low:
      no_follow_up: {medium: 0.6, low: 0.4}
      relevant:
        easy:      {medium: 0.3, low: 0.7}
        moderate:  {medium: 0.2, low: 0.8}
        difficult: {medium: 0.1, low: 0.9}
      irrelevant: {medium: 0.1, low: 0.9}
      none:       {low: 1}
