"""Bad input of ``symswim navigate`` (issue 27).

A target or start inside an obstacle or outside the box, and an unreachable target, need an
obstacles file: tests/test_navigation_planner.py (to move here with ``make_files``).
"""

CASES = [
    (["navigate", "A", "--to=1,0,0", "--tol=0"], "--tol must be positive"),
    (["navigate", "A", "--to=1,0,0", "--tol=-1"], "--tol must be positive"),
    (["navigate", "A", "--to=1,0,0", "--turn-rate-max=0"], "--turn-rate-max must be positive"),
    (["navigate", "A", "--to=1,0,0", "--obstacles={d}/broken.toml"], "not valid TOML"),
    (["navigate", "A", "--to=1,0,0", "--obstacles={d}/group_one.toml"],
     "unknown key 'swimmer'"),
    (["navigate", "A", "--to=1,0,0", "--obstacles={d}/nonexistent.toml"],
     "cannot read obstacles file"),
    (["navigate", "A", "--to=1um,0,0"], "unit strings need the swimmer's [physical]"),
    (["navigate", "A", "--to=1,0"], "--to must be X,Y,Z"),
    (["navigate", "A", "--to=1,0,0", "--protocol=out.csv"], "no [physical] table"),
]
