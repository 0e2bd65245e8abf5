"""The dialogue model and its compilation into the engine's arrays: the paper's one-step MDP
(``mdp``), sessions of many turns with moving engagement (``session``), and the POMDP of a
robot that does not see engagement (``pomdp``). Imports base and profiles only."""
