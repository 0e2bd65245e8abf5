# yaml-language-server: $schema=../../docs/profile.schema.json
# Simulated user 1, without cognitive impairment, in sessions of 20 turns. The responses are the paper's
# (users/unimpaired.yaml); the dynamics are illustrative, not measured, and the same for
# the four users: follow-ups tire, rest (no follow-up) restores.
name: unimpaired-sessions
cognition: unimpaired
description: Simulated user 1, an older adult without cognitive impairment, in 20-turn sessions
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
