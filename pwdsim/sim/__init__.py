"""Stage 2, simulation, in sub-stages whose imports run one way (docs/architecture.md):

``model`` (the dialogue compiled into arrays) → ``exact`` (the exact solvers and references)
→ ``learners`` (one module per learner, and the registry) → ``engine`` (the compiled kernels
and replicas) → the orchestration here: a run's settings (``settings``, read by
``settings_file``, defaults once in ``defaults``), jobs with their exact references
(``jobs``), the experiments (``experiment.train``, ``compare``, ``run``), one session turn by
turn (``play``) and the statistics of many replicas (``stats``). ``jit`` is the sub-stages'
common base: how every compiled function is declared. It imports the profiles stage, never
results, reports or the command line.
"""
