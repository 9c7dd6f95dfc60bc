"""Bad input of the closed loop's robust terminal set, ``transition --feedback
--robust-models=K`` (session 7): refused up front (before the design), one line naming the
option."""

#: A's transition at the operating point of tests/test_feedback.py
TR = ["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--N=10"]

CASES = [
    (TR + ["--robust-models=4"], "--robust-models needs --feedback"),
    (TR + ["--feedback", "--sample=20", "--robust-models=-1"],
     "--robust-models must be an integer in [0, 100], got -1"),
    (TR + ["--feedback", "--sample=20", "--robust-models=1000"],
     "--robust-models must be an integer in [0, 100], got 1000"),
    (TR + ["--feedback", "--sample=20", "--robust-models=two"], "--robust-models"),
]
