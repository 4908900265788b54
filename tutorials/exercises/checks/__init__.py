"""The shipped checks of the exercises, one module per exercise, named like it.

Each module holds ``NAME`` (the PASS/FAIL line's name), ``FUNCTIONS`` (the
names of the student's functions, in the order ``compare`` takes them), the
reference written out (a formula term by term, a loop, or finite
differences: never the package's function the exercise asks for) and
``compare(*functions, seed=SEED, cases=CASES)``, which raises AssertionError
where the student's functions differ from the reference. ``seed`` and
``cases`` choose the inputs: the students' check uses the defaults, the
lecturer's hidden cases (grade.py --hidden) others. A new case goes into
``CASES`` (or ``compare``) of its exercise, nowhere else.

The students' files never hold the reference: ``python exNN_*.py`` imports
its check from here (checking.self_check), and grade.py runs it in the
grader's own process, on the student's functions run in a process of their
own (remote.py).
"""
