"""Stage 2, simulation: settings, the compiled model, the engine, the learners, the solver.

``settings``/``settings_file`` hold a run's settings and read them; ``mdp`` compiles a profile
into dense arrays; ``kernel`` (numba, declared through ``jit``) runs a replica; ``replicas``,
``seeding``, ``metrics`` and ``stats`` make many replicas into curves with intervals, in worker
processes of ``pool`` for a large run (``interrupts`` holds Ctrl-C back where it must wait);
``solve`` is the exact optimum; ``experiment.train``, ``compare`` and ``run`` are the
experiments. ``learners/`` holds one module per learner and their registry. It imports the
profiles stage, never results, reports or the command line.
"""
