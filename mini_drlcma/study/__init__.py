"""The study machinery around the method: what runs trials and keeps their files.

- :mod:`.results`: a trial's result and policy files
- :mod:`.lockstep`: a CMA-ES generation's candidates played together
- :mod:`.runtime`: the variants by name, worker processes, checkpoints, presets
- :mod:`.branching`: several switch points from one DRL run
- :mod:`.intervals`: the interval of a mean over seeds (bootstrap, Student's t, or none)
- :mod:`.experiment`: trials in parallel, tables, figures
- :mod:`.cli`: the flags and file checks shared by the main job and the tutorials
- :mod:`.folders`: a run's output folder, never written over, and ``--resume``
- :mod:`.progress`: a long run's progress lines, wall clock and Ctrl-C

No module of the paper's path imports from here.
"""
