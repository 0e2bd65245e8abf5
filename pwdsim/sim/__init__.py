"""Stage 2, simulation: settings, the compiled model, the engine, the learners, the solver.

``settings``/``settings_file`` hold a run's settings and read them; ``mdp`` compiles a profile
into dense arrays; ``kernel`` (numba, declared through ``jit``) runs a replica of any learner,
``q_kernel`` Q-learning's, with numpy's PCG64 inlined (``pcg64``); ``replicas``, ``seeding``,
``metrics`` and ``stats`` make many replicas into curves with intervals, in threads on every
core (``threads``) or in worker processes of ``pool`` when asked (``interrupts`` holds Ctrl-C
back where it must wait);
``solve`` is the exact optimum; ``experiment.train``, ``compare`` and ``run`` are the
experiments. ``learners/`` holds one module per learner and their registry. It imports the
profiles stage, never results, reports or the command line.
"""
