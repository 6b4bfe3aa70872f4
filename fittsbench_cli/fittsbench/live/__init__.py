"""Live sessions: a person drives the scenario's trials from a browser.

``fittsbench live`` serves one page (ring, active target, displayed point) and runs the same
trial step as a simulated run, locked to wall-clock time, with a live operator whose stick
position comes from the page's pointer, gamepad or 3-D mouse. Each finished trial lands in the
result folder as the simulated run's parts do, so ``score``, ``compare``, ``calibrate`` and
``validate`` read the folder unchanged.

Modules: ``questionnaires`` (the items asked after each condition), ``protocol`` (the
participant's plan: conditions, practice, what is done), ``timing`` (per-step timing and the
bound a trial is marked against), ``operator`` (the live operator and its input channel),
``study`` (the study folder: parts, questionnaires, timing, the assembled and scored tables),
``server`` (the web app and the session it drives).
"""
