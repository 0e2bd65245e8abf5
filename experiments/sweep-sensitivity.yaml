# How sensitive is the paper's Table VI to its numbers? 100 perturbed copies of each paper
# user, every relevant and irrelevant rate moved by up to +-0.05 (each copy valid under the
# paper's rules, docs/sweeps.md), at every engagement level: how often does Table VI's policy
# stay the exact optimum, and how often does each learner find the copy's optimum?
# 4 users x 100 copies x 3 levels x 4 learners = 4,800 cells: run it with --yes.
description: Table VI's sensitivity to +-0.05 in the paper's profiles, and the learners on it
experiment: paper
settings:
  seeds: 50                  # replicas per cell (the paper's study uses 100; 50 fits an hour)
axes:
  profiles:
    - {profile: unimpaired, perturb: {spread: 0.05, copies: 100, seed: 1}}
    - {profile: mci, perturb: {spread: 0.05, copies: 100, seed: 2}}
    - {profile: moderate, perturb: {spread: 0.05, copies: 100, seed: 3}}
    - {profile: severe, perturb: {spread: 0.05, copies: 100, seed: 4}}
  engagement: [all]
  learners: [q-learning, epsilon-decay, ucb1, thompson-structured]
