# yaml-language-server: $schema=../../docs/profile.schema.json
# Simulated user 3, moderate dementia, in sessions of 20 turns, with a caregiver the robot can
# call, a safety limit on the turns spent at low engagement, and a camera that reads
# engagement at every turn, right about 75% of the time. The responses are the paper's
# (Yuan et al., Table IV); the dynamics are those of moderate-sessions, the caregiver and the
# limit those of moderate-caregiver, the camera that of moderate-camera: all illustrative,
# not measured (docs/caregiver.md, docs/sensing.md).
name: moderate-caregiver-camera
cognition: moderate
description: Simulated user 3, moderate dementia, in 20-turn sessions, with a caregiver, a safety limit and an every-turn camera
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
caregiver:
  source: illustrative, not measured (pwdsim docs/caregiver.md)
  cost: 1.5                           # reward points a call costs (the caregiver's time)
  comes: 0.9                          # the chance the caregiver comes when called
  after: {high: 0.6, medium: 0.4}     # the person's engagement after a visit
  otherwise: {medium: 0.5, low: 0.5}  # the engagement after a call nobody answered
safety:
  low_turns: 3                        # at most 3 turns a session at low engagement, in expectation
sensors:
  camera:
    source: illustrative; facial-engagement classifiers report 60-80% accuracy
    # What the camera reads when the person is at each level: at low engagement it says
    # low 3 times in 4, medium once in 5 and high once in 20.
    reads:
      high:   {high: 0.8, medium: 0.15, low: 0.05}
      medium: {high: 0.15, medium: 0.7, low: 0.15}
      low:    {high: 0.05, medium: 0.2, low: 0.75}
    cost: 0
    when: every-turn
