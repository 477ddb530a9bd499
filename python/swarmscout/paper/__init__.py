"""The paper: its analytic baselines, its Figures 3-6, its claims, and the studies beyond it.

- [`analytic`][swarmscout.paper.analytic]: the analytic baselines (docs/model.md section 9).
- [`grid`][swarmscout.paper.grid]: the reproduction's grid (planners, r_c, N_m, t_d) and sweeps.
- [`figures`][swarmscout.paper.figures]: Figures 3-6 from the aggregate table (docs/model.md section 10).
- [`claims`][swarmscout.paper.claims]: the paper's claims as checks (docs/model.md section 11).
- [`reproduce`][swarmscout.paper.reproduce]: [`reproduce`][swarmscout.paper.reproduce.reproduce], all of it at once.
- [`study`][swarmscout.paper.study]: the hybrid-planner study the paper announced.
"""
