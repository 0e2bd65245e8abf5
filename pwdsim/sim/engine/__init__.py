"""The compiled engine: a ``Job`` (plain arrays, made by ``pwdsim.sim.jobs``) run replica by
replica. The kernels (``kernel`` for any learner, ``q_kernel`` for Q-learning, with numpy's
PCG64 inlined in ``pcg64``), the generators (``seeding``), one chunk of replicas and its
summary (``replicas``, ``metrics``), replicas in threads (``threads``, the default) or worker
processes (``pool``), and where Ctrl-C waits (``interrupts``). Imports ``model`` and
``learners``; never an exact solver: the references come in the job (a test checks)."""
