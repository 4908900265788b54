"""The lecturer's solutions of tutorials/exercises/, written out in plain NumPy.

One module per exercise, named like it. Each holds the solved functions, the
tuple ``SOLUTION`` (the arguments that make the exercise's ``check()`` PASS,
in the order of its parameters) and ``WRONG``: plausible wrong answers a
student hands in, ``{what is wrong: tuple of functions}``, each of which
the check must FAIL (tests/test_exercises.py proves both).
"""
