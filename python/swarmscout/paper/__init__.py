"""The paper: its analytic baselines, its Figures 3-6, its claims, and the studies beyond it.

- :mod:`~swarmscout.paper.analytic`: the analytic baselines (docs/model.md section 9).
- :mod:`~swarmscout.paper.grid`: the reproduction's grid (planners, r_c, N_m, t_d) and sweeps.
- :mod:`~swarmscout.paper.figures`: Figures 3-6 from the aggregate table (docs/model.md section 10).
- :mod:`~swarmscout.paper.claims`: the paper's claims as checks (docs/model.md section 11).
- :mod:`~swarmscout.paper.reproduce`: :func:`~swarmscout.paper.reproduce.reproduce`, all of it at once.
- :mod:`~swarmscout.paper.study`: the hybrid-planner study the paper announced.
"""
