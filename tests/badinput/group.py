"""Bad input of ``symswim group navigate`` and the group's expensive requests (issues 28, 32).

Each row: exit 2 and one stderr line containing the fragment. The refusals of issue 32 come
from estimates made before any solve (``symswim.group.costs``: measured rates).
"""

CASES = [
    # group navigate (issue 28)
    (["group", "navigate", "{d}/grp_identical.toml", "--targets=5,0,0:0,5,0"],
     "cannot be reached with stable drivings"),
    (["group", "navigate", "{d}/grp_single.toml", "--targets=5,0,0:0,5,0"], "has one swimmer"),
    (["group", "navigate", "A_pair", "--targets=5,0,0:0,5,0:1,1,1"],
     "--targets must give 2 points"),
    (["group", "navigate", "A_pair", "--targets=5,0,0"], "--targets must give 2 points"),
    (["group", "navigate", "A_pair", "--targets=5,0:0,5,0"], "each point must be X,Y,Z"),
    (["group", "navigate", "A_pair", "--targets=5,0,0,0,5,0"], "--targets must give 2 points"),
    (["group", "navigate", "A_pair", "--targets=5,nan,0:0,5,0"], "must be finite"),
    (["group", "navigate", "A_pair", "--targets=5um,0,0:0,5,0"], "unit strings need"),
    (["group", "navigate", "A_pair", "--targets=5,0,0:0,5,0", "--from=0,0,0"],
     "--from must give 2 points"),
    (["group", "navigate", "A_pair", "--targets=5,0,0:0,5,0", "--tol=0"], "--tol must be > 0"),
    (["group", "navigate", "A_pair", "--targets=5,0,0:0,5,0", "--protocol=x.csv"],
     "--protocol needs --field"),
    (["group", "navigate", "A_pair", "--targets=1e6,0,0:0,1e6,0"],
     "lower --targets (closer targets) or --iterations"),
    # group navigate --method / --budget (issue 28 item 2, session 7)
    (["group", "navigate", "A_pair", "--targets=5,0,0:0,5,0", "--method=best"],
     "argument --method: invalid choice: 'best'"),
    (["group", "navigate", "A_pair", "--targets=5,0,0:0,5,0", "--budget=-1"],
     "--budget must be a positive number of seconds"),
    (["group", "navigate", "A_pair", "--targets=5,0,0:0,5,0", "--budget=nan"],
     "--budget must be a positive number of seconds"),
    # issue 32: refused up front, naming the option that lowers the request
    (["group", "steer", "A_pair", "--targets=2,-2", "--N=100000000"], "--N must be at most"),
    (["group", "steer", "A_pair", "--targets=2,-2", "--robustness=1000000000"],
     "lower --robustness"),
    (["group", "steer", "A_pair", "--targets=1e6,-1e6", "--method=phases"],
     "lower --targets (closer targets)"),
    (["group", "steer", "A_pair", "--targets=2,-2", "--langevin=30",
      "--noise-trials=1000000000"], "lower --noise-trials"),
    (["group", "map", "A_pair", "--t-drift=1e15"], "lower --n-Ma / --n-cos-psi, --t-drift"),
    (["group", "map", "A_pair", "--n-Ma=400", "--n-cos-psi=400"],
     "lower --n-Ma / --n-cos-psi, --t-drift, or give --no-drift"),
    (["group", "map", "A_pair", "--n-Ma=100000", "--n-cos-psi=100000"],
     "lower --n-Ma / --n-cos-psi"),
]


def make_files(d):
    """Two identical swimmers (no driving separates them) and a one-swimmer group."""
    (d / "grp_identical.toml").write_text('name = "same"\nsource = "two copies of A"\n'
                                          '[[swimmer]]\nfile = "A"\nlabel = "a"\n'
                                          '[[swimmer]]\nfile = "A"\nlabel = "b"\n')
    (d / "grp_single.toml").write_text('name = "one"\nsource = "A alone"\n'
                                       '[[swimmer]]\nfile = "A"\n')
