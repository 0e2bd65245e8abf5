# Mistakes in learners' hyperparameters, as an experiment file writes them.
agent: ucb-discounted
ucb_c: -1.0
ucb_discount: 1.5
thompson_exact_below: "many"
psrl_grid: 2.5
psrl_gird: 4
