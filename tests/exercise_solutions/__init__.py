"""The lecturer's solutions of tutorials/exercises/, written out in plain NumPy.

One module per exercise, named like it. Each holds the solved functions, the
tuple ``SOLUTION`` (the arguments that make the exercise's ``check()`` PASS,
in the order of its parameters) and ``WRONG``: plausible wrong answers a
student hands in, ``{what is wrong: tuple of functions}``, each of which
the check must FAIL; ex01–ex09 also ``RIGHT``, ``{the style: tuple of
functions}``: correct answers written otherwise (a loop, einsum, another
equivalent formula), each of which the check and the hidden cases must PASS
(tests/test_exercises.py proves all three).
"""
