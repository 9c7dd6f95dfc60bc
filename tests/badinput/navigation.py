"""Bad input of ``symswim navigate`` (issue 27) and of the closed loops of ``navigate
--feedback`` and ``transition --feedback`` (issue 32: refused up front, naming the option,
never a hang or a ``KeyError``).

The file-based rows (a target or start inside an obstacle or outside the box, an unreachable
target) read the obstacles files that :func:`make_files` writes: ``nav_obs.toml`` (a sphere of
radius 0.6 at (1.5, 0, 0), clearance 0.1, the box [-2, 5] x [-3, 3] x [-3, 3]) and
``nav_wall.toml`` (a cylinder of radius 2 across a chamber 2 wide: no way past it).
"""

NAV = ["navigate", "A", "--Ma-bounds=0,0.026"]
OBS = NAV + ["--obstacles={d}/nav_obs.toml"]
#: A's transition at the operating point of tests/test_feedback.py, N = 10 (about a second)
TR = ["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--N=10",
      "--feedback"]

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
    # obstacles files (moved from tests/test_navigation_planner.py)
    (OBS + ["--to=1.5,0,0"], "the target (1.5, 0, 0) lies inside obstacle 1"),
    (OBS + ["--from=1.5,0,0", "--to=3,0,0"], "the start (1.5, 0, 0) lies inside obstacle 1"),
    (OBS + ["--from=0.85,0,0", "--to=3,0,0"], "closer than the clearance to obstacle 1"),
    (OBS + ["--to=9,0,0"], "the target (9, 0, 0) lies outside the box"),
    (OBS + ["--from=-5,0,0", "--to=3,0,0"], "the start (-5, 0, 0) lies outside the box"),
    (OBS + ["--to=3,0,0", "--rig=helmholtz-12mT"], "--rig needs --field"),
    (OBS + ["--to=3,0,0", "--Ma-bounds=1,0"], "LO <= HI"),
    (NAV + ["--obstacles={d}/nav_wall.toml", "--from=-5,0,0", "--to=5,0,0", "--tol=0.1"],
     "no clearance-keeping path"),
    (NAV + ["--to=2,0,0", "--flow=vortex:1"], "unknown flow kind 'vortex'"),
    # navigate --follow
    (NAV + ["--follow=helix:1,2"], "needs 3 numbers"),
    (NAV + ["--follow=helix:1,-2,1"], "finite and > 0"),
    (NAV + ["--follow=helix:1,2,1", "--to=1,0,0"], "--to does not go with --follow"),
    (NAV + ["--follow={d}/nav_curve.csv"], "row 2 is not x,y,z"),
    (NAV + ["--follow={d}/nonexistent.csv"], "cannot read curve file"),
    (NAV + ["--follow=helix:1,2,1", "--lookahead=0"], "--lookahead must be positive"),
    (NAV + ["--from=1,0,0"], "navigate needs --to=X,Y,Z"),
    # navigate --feedback
    (NAV + ["--to=2,0,0", "--sample=10"], "--sample needs --feedback"),
    (NAV + ["--to=2,0,0", "--feedback"], "--feedback needs --sample=DT"),
    (NAV + ["--to=2,0,0", "--feedback", "--sample=0"], "--sample must be finite and > 0"),
    (NAV + ["--to=2,0,0", "--feedback", "--sample=10", "--noise=-1"],
     "--noise must be finite and >= 0"),
    (NAV + ["--to=2,0,0", "--feedback", "--sample=10", "--trials=1000000000"],
     "--trials must be an integer in [1, 10000]"),
    (NAV + ["--to=2,0,0", "--feedback", "--sample=10", "--perturb=0.6,3"],
     "--perturb must be REL in [0, 0.5]"),
    (NAV + ["--to=2,0,0", "--feedback", "--sample=10ms"], "a time with units needs --field"),
    # transition --feedback (issue 32: hangs and a KeyError before)
    (TR + ["--sample=1e9"], "--sample 1e+09 is longer than the closed loop's time limit"),
    (TR + ["--sample=10", "--delay=1e9"], "--delay 1e+09 is longer than the closed loop's"),
    (TR + ["--sample=10", "--trials=1000000000"], "--trials must be an integer in [1, 10000]"),
    (TR + ["--sample=1e-9"], "re-plans per trial"),
]


def make_files(d):
    """The obstacles files of the rows above."""
    (d / "nav_obs.toml").write_text('clearance = 0.1\n[[sphere]]\ncentre = [1.5, 0, 0]\n'
                                    'radius = 0.6\n[box]\nlower = [-2, -3, -3]\n'
                                    'upper = [5, 3, 3]\n')
    (d / "nav_wall.toml").write_text('clearance = 0.1\n[[cylinder]]\npoint = [0, 0, 0]\n'
                                     'direction = [0, 0, 1]\nradius = 2.0\n[box]\n'
                                     'lower = [-10, -1, -1]\nupper = [10, 1, 1]\n')
    (d / "nav_curve.csv").write_text("x,y,z\n0,0,0\n1,0\n")
