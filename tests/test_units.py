"""Units at the edges: unit strings, the [physical] table of swimmer files, the driving options.

Reference values are exact SI definitions (1 mT = 1e-3 T, 1 Hz = 2 pi rad/s, 1 cP = 1 mPa s,
1 rpm = 1/60 Hz, 20 degC = 293.15 K) and the scaling of the paper's section 2
(``Ma = alpha eta l^3 / (|m| B)``)."""

import argparse
import json
import math

import pytest

from symswim import load_swimmer
from symswim.cli import main
from symswim.commands._common import add_driving, quantity, resolve_driving, resolve_mason
from symswim.errors import InputError, SymswimError
from symswim.swimmer import WATER_VISCOSITY_20C, Physical, Scaling, swimmer_from_dict
from symswim.units import format_quantity, parse_quantity

ACCEPTED = [
    ("5mT", "field", 5e-3), ("5 mT", "field", 5e-3), ("0.005", "field", 5e-3),
    ("1T", "field", 1.0), ("20uT", "field", 2e-5), ("20µT", "field", 2e-5),  # micro sign
    ("20μT", "field", 2e-5),  # Greek mu
    ("1.5e-3 T", "field", 1.5e-3),
    ("20Hz", "frequency", 20.0), ("2 kHz", "frequency", 2000.0), ("0 Hz", "frequency", 0.0),
    (f"{2 * math.pi!r} rad/s", "frequency", 1.0), ("360 deg/s", "frequency", 1.0),
    ("60 rpm", "frequency", 1.0), ("1/s", "frequency", 1.0),
    ("3m", "length", 3.0), ("3mm", "length", 3e-3), ("20um", "length", 2e-5),
    ("20µm", "length", 2e-5), ("20 nm", "length", 2e-8), ("1e-5", "length", 1e-5),
    ("2s", "time", 2.0), ("5ms", "time", 5e-3), ("1 min", "time", 60.0),
    ("1Pa*s", "viscosity", 1.0), ("1mPa*s", "viscosity", 1e-3), ("1 mPa s", "viscosity", 1e-3),
    ("1 cP", "viscosity", 1e-3),
    ("1e-12 A*m^2", "moment", 1e-12), ("1e-12 A m^2", "moment", 1e-12),
    ("1e-12 J/T", "moment", 1e-12),
    ("1000 kg/m^3", "density", 1000.0), ("1 g/cm^3", "density", 1000.0),
    ("293.15K", "temperature", 293.15), ("20 degC", "temperature", 293.15),
    ("12 um/s", "speed", 1.2e-5), ("1 um^3", "volume", 1e-18),
    ("5 mT/s", "field_rate", 5e-3), ("1 kHz/s", "frequency_rate", 1000.0),
]


@pytest.mark.parametrize("text, dimension, expected", ACCEPTED)
def test_accepted_unit_strings(text, dimension, expected):
    allow_zero = expected == 0
    assert parse_quantity(text, dimension, allow_zero=allow_zero) == pytest.approx(
        expected, rel=1e-12, abs=0)


def test_powers_of_ten_are_exact():
    # 20 * 1e-6 = 1.9999999999999998e-05 in floating point; the parser keeps decimal values
    assert parse_quantity("20um", "length") == 2e-05
    assert parse_quantity("0.1 um", "length") == 1e-07
    assert parse_quantity("3.3 mm", "length") == 0.0033


REJECTED = [
    ("5m", "field", "is not a field"),           # a length
    ("5 G", "field", "is not a field"),          # pint's gauss is CGS-Gaussian, not SI
    ("20Hz", "length", "is not a length"),
    ("1 Pa", "viscosity", "is not a viscosity"),
    ("5 foo", "field", "unknown unit"),
    ("5 mT mT", "field", "is not a field"),
    ("5**T", "field", "cannot read the unit"),
    ("2*3 T", "field", "cannot read the unit"),
    ("3 (m", "length", "cannot read the unit"),
    ("1 m/", "length", "cannot read the unit"),
    ("20 parsecs?", "length", "cannot read the unit"),
    ("20 wombats", "length", "unknown unit"),
    ("mT", "field", "not a field quantity"),
    ("", "field", "not a field quantity"),
    ("nan", "field", "not a field quantity"),
    ("inf mT", "field", "not a field quantity"),
    ("1e999 T", "field", "finite"),
    ("-5mT", "field", "positive"),
    ("0", "field", "positive"),
    ("-300 degC", "temperature", "positive"),
    ("5mT", "colour", "unknown dimension"),
]


@pytest.mark.parametrize("text, dimension, fragment", REJECTED)
def test_rejected_unit_strings_are_one_line(text, dimension, fragment):
    with pytest.raises(InputError) as info:
        parse_quantity(text, dimension)
    message = str(info.value)
    assert fragment in message and "\n" not in message


def test_bare_numbers_do_not_need_pint():
    # bare numbers never build the registry (start-up cost; see the module docstring)
    from symswim import units

    units._registry.cache_clear()
    assert parse_quantity("0.005", "field") == 0.005
    assert parse_quantity(2.5, "length") == 2.5
    assert units._registry.cache_info().currsize == 0


@pytest.mark.parametrize("value, dimension, text", [
    (1.2e-5, "speed", "12 µm/s"), (0.005, "field", "5 mT"), (20.0, "frequency", "20 Hz"),
    (2e-5, "length", "20 µm"), (1.0016e-3, "viscosity", "1 mPa s"), (3.2, "time", "3.2 s"),
    (0.0125, "time", "12.5 ms"), (999.96e-6, "length", "1 mm"), (1e-12, "moment", "1e-12 A m²"),
    (-1.2e-5, "speed", "-12 µm/s"), (1500.0, "frequency", "1.5 kHz"),
])
def test_format_quantity(value, dimension, text):
    assert format_quantity(value, dimension) == text


@pytest.mark.parametrize("value, dimension", [(1.2e-5, "speed"), (0.005, "field"),
                                              (37.5, "frequency"), (2.5e-5, "length")])
def test_format_then_parse_round_trip(value, dimension):
    text = format_quantity(value, dimension).replace("Pa s", "Pa*s")
    assert parse_quantity(text, dimension) == pytest.approx(value, rel=1e-12)


# -- [physical] ---------------------------------------------------------------------------
def test_physical_mason_matches_scaling():
    ph = Physical(length=2e-5, moment=1e-12)
    assert ph.viscosity == WATER_VISCOSITY_20C == 1.0016e-3
    B, f = 5e-3, 20.0
    expected = 2 * math.pi * f * 1.0016e-3 * (2e-5) ** 3 / (1e-12 * B)  # Ma = alpha t_c
    assert ph.mason(B, f) == pytest.approx(expected, rel=1e-14)
    assert ph.frequency(B, ph.mason(B, f)) == pytest.approx(f, rel=1e-14)
    sc = ph.scaling(B)
    assert isinstance(sc, Scaling)
    assert sc.velocity == pytest.approx(1e-12 * B / (1.0016e-3 * (2e-5) ** 2), rel=1e-14)


@pytest.mark.parametrize("table, fragment", [
    ({"moment": 1e-12}, "lacks length"),
    ({"length": 1e-5}, "lacks moment"),
    ({"length": -1e-5, "moment": 1e-12}, "positive"),
    ({"length": 0.0, "moment": 1e-12}, "positive"),
    ({"length": math.nan, "moment": 1e-12}, "positive and finite"),
    ({"length": math.inf, "moment": 1e-12}, "positive and finite"),
    ({"length": True, "moment": 1e-12}, "must be a number"),
    ({"length": [1, 2], "moment": 1e-12}, "must be a number"),
    ({"length": "20 Hz", "moment": 1e-12}, "is not a length"),
    ({"length": "20 wombats", "moment": 1e-12}, "unknown unit"),
    ({"length": 1e-5, "moment": 1e-12, "viscosity": -1.0}, "viscosity"),
    ({"length": 1e-5, "moment": 1e-12, "temperature": 0}, "temperature"),
    ({"length": 1e-5, "moment": 1e-12, "colour": "red"}, "unknown key(s) colour"),
    ({"length": 1e-5, "moment": 1e-12, "centre_of_mass": [0, 0]}, "3 finite numbers"),
    ({"length": 1e-5, "moment": 1e-12, "centre_of_mass": [0, 0, math.nan]}, "3 finite"),
])
def test_physical_validation_is_one_line(table, fragment):
    data = _A_data()
    data["physical"] = table
    with pytest.raises(InputError) as info:
        swimmer_from_dict(data, where="mine.toml")
    message = str(info.value)
    assert message.startswith("mine.toml: [physical]") and fragment in message
    assert "\n" not in message


def _A_data():
    import tomllib

    from symswim import problems

    return tomllib.loads(problems.swimmer_file("A").read_text(encoding="utf-8"))


def test_physical_round_trip_is_lossless(tmp_path):
    ph = Physical(length=0.1 + 0.2, moment=1.234567890123e-13, viscosity=8.9e-4,
                  density=2.7e3, fluid_density=998.2071, temperature=310.15,
                  volume=1e-17 / 3, centre_of_mass=(0.1, -0.2, 1 / 3),
                  centre_of_volume=(0.0, 0.0, 0.0))
    sw = load_swimmer("A").with_physical(ph)
    path = sw.save(tmp_path / "A_phys.toml")
    back = load_swimmer(path)
    assert back.physical == ph  # exact: floats are written with repr
    assert back.to_toml() == sw.to_toml()
    assert (back.M12 == sw.M12).all() and (back.magnetisation == sw.magnetisation).all()
    assert load_swimmer("A").with_physical(None).physical is None
    assert "[physical]" not in load_swimmer("A").to_toml()


def test_physical_table_accepts_unit_strings(tmp_path):
    text = load_swimmer("A").to_toml() + (
        '\n[physical]\nlength = "20um"\nmoment = "1e-12 A*m^2"\nviscosity = "1 mPa*s"\n'
        'temperature = "20 degC"\n')
    f = tmp_path / "A_units.toml"
    f.write_text(text)
    ph = load_swimmer(f).physical
    assert (ph.length, ph.moment, ph.viscosity) == (2e-5, 1e-12, 1e-3)
    assert ph.temperature == pytest.approx(293.15, abs=1e-12)


# -- driving options ----------------------------------------------------------------------
def _parser(required=True):
    p = argparse.ArgumentParser()
    add_driving(p, required=required)
    return p


def _A_phys():
    return load_swimmer("A").with_physical(Physical(length=2e-5, moment=1e-12))


def test_resolve_mason_all_combinations():
    sw = _A_phys()
    ph = sw.physical
    p = _parser()
    assert resolve_mason(p.parse_args(["--Ma=0.015"]), load_swimmer("A")) == 0.015
    d = resolve_driving(p.parse_args(["--field=5mT", "--frequency=20Hz"]), sw)
    assert d.Ma == pytest.approx(ph.mason(5e-3, 20.0), rel=1e-14)
    assert (d.field, d.frequency) == (5e-3, 20.0)
    d2 = resolve_driving(p.parse_args([f"--Ma={d.Ma!r}", "--field=5mT"]), sw)
    assert d2.frequency == pytest.approx(20.0, rel=1e-13)
    d3 = resolve_driving(p.parse_args([f"--Ma={d.Ma!r}", "--frequency=20Hz"]), sw)
    assert d3.field == pytest.approx(5e-3, rel=1e-13)
    assert d.scaling(sw).field == 5e-3
    assert resolve_mason(_parser(required=False).parse_args([]), sw) is None


@pytest.mark.parametrize("argv, fragment", [
    ([], "required"),
    (["--field=5mT"], "go together"),
    (["--frequency=20Hz"], "go together"),
    (["--Ma=0.1", "--field=5mT", "--frequency=20Hz"], "not all three"),
    (["--Ma=0", "--frequency=20Hz"], "undetermined"),
])
def test_resolve_driving_errors(argv, fragment):
    with pytest.raises(SymswimError, match=fragment):
        resolve_driving(_parser().parse_args(argv), _A_phys())


def test_field_needs_physical_data():
    with pytest.raises(SymswimError, match=r"no \[physical\] table"):
        resolve_driving(_parser().parse_args(["--field=5mT", "--frequency=20Hz"]),
                        load_swimmer("A"))


def test_quantity_type_raises_argparse_error():
    with pytest.raises(argparse.ArgumentTypeError, match="is not a field"):
        quantity("field")("5 m")


# -- command line -------------------------------------------------------------------------
def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def a_phys_file(tmp_path):
    return str(_A_phys().save(tmp_path / "A_phys.toml"))


def test_equilibria_with_field_and_frequency_equals_bare_Ma(capsys, a_phys_file):
    sw = load_swimmer(a_phys_file)
    f = sw.physical.frequency(5e-3, 0.015)
    code, out, err = run(capsys, "equilibria", a_phys_file, "--field=5mT",
                         f"--frequency={f!r}Hz", "--cos-psi=0.01", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    code, out0, _ = run(capsys, "equilibria", "A", "--Ma=0.015", "--cos-psi=0.01", "--json")
    d0 = json.loads(out0)
    assert d["Ma"] == pytest.approx(0.015, rel=1e-12)
    assert (d["count"], d["stable_count"]) == (d0["count"], d0["stable_count"]) == (8, 2)


@pytest.mark.parametrize("argv, fragment", [
    (["--field=5", "--frequency=20Hz"], None),  # bare number = 5 T: accepted (see below)
    (["--field=5 parsecs", "--frequency=20Hz"], "argument --field"),
    (["--field=5m", "--frequency=20Hz"], "is not a field"),
    (["--field=-5mT", "--frequency=20Hz"], "positive"),
    (["--field=5mT", "--frequency=-1Hz"], "non-negative"),
    (["--field=5mT", "--frequency=20m"], "is not a frequency"),
    (["--field=5mT"], "go together"),
    (["--Ma=0.01", "--field=5mT", "--frequency=20Hz"], "not all three"),
])
def test_bad_driving_options_are_one_line_exit_2(capsys, a_phys_file, argv, fragment):
    code, out, err = run(capsys, "equilibria", a_phys_file, *argv, "--cos-psi=0", "--json")
    if fragment is None:
        assert code == 0
        return
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and fragment in err and "Traceback" not in err


def test_field_without_physical_data_is_one_line(capsys):
    code, out, err = run(capsys, "equilibria", "A", "--field=5mT", "--frequency=20Hz",
                         "--cos-psi=0")
    assert code == 2 and out == "" and err.count("\n") == 1 and "[physical]" in err


# -- physical outputs: the non-dimensional result times the scaling ------------------------
def test_equilibria_si_keys_are_scaled_nondimensional_values(capsys, a_phys_file):
    code, out, err = run(capsys, "equilibria", a_phys_file, "--field=5mT", "--frequency=2Hz",
                         "--cos-psi=0.01", "--json")
    assert code == 0, err
    d = json.loads(out)
    ph = load_swimmer(a_phys_file).physical
    sc = ph.scaling(5e-3)
    assert d["field_T"] == 5e-3 and d["frequency_Hz"] == pytest.approx(2.0, rel=1e-12)
    assert d["t_c_s"] == pytest.approx(1.0016e-3 * (2e-5) ** 3 / (1e-12 * 5e-3), rel=1e-12)
    for e in d["equilibria"]:
        assert e["speed_m_per_s"] == pytest.approx(e["v_ax"] * sc.velocity, rel=1e-12)
        assert e["pitch_m"] == pytest.approx(e["pitch"] * 2e-5, rel=1e-12)
        assert e["radius_m"] == pytest.approx(e["radius"] * 2e-5, rel=1e-12)
        # the pitch is the distance per field turn: speed = pitch x frequency
        assert e["speed_m_per_s"] == pytest.approx(e["pitch_m"] * 2.0, rel=1e-9)
    # step-out: the fold at cos psi = 0.01 (Ma_so ~ 0.0333 for A, cf. sigma1 = 0.0333)
    assert d["stepout_Ma"] == pytest.approx(0.0333, abs=2e-4)
    assert d["stepout_frequency_Hz"] == pytest.approx(ph.frequency(5e-3, d["stepout_Ma"]))
    # the non-dimensional keys are unchanged
    code, out0, _ = run(capsys, "equilibria", "A", f"--Ma={d['Ma']!r}", "--cos-psi=0.01",
                        "--json")
    d0 = json.loads(out0)
    assert [e["v_ax"] for e in d0["equilibria"]] == pytest.approx(
        [e["v_ax"] for e in d["equilibria"]], rel=1e-12)


def test_simulate_si_keys(capsys, a_phys_file):
    code, out, err = run(capsys, "simulate", a_phys_file, "--field=5mT", "--frequency=2Hz",
                         "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=3000", "--json")
    assert code == 0, err
    d = json.loads(out)
    sc = load_swimmer(a_phys_file).physical.scaling(5e-3)
    assert d["t_end_s"] == pytest.approx(3000 * sc.time, rel=1e-12)
    assert d["x_final_m"] == pytest.approx([x * 2e-5 for x in d["x_final"]], rel=1e-12)
    assert d["converged_to"] is not None and d["speed_m_per_s"] > 0


# -- hydro --length writes [physical]; identify reads lab units -----------------------------
def test_hydro_length_writes_the_physical_table(capsys, tmp_path):
    f = tmp_path / "beads.toml"
    code, out, err = run(capsys, "hydro", "beads", "--three-bead=90", "--length=1um",
                         "--moment=1e-14A*m^2", "--panels=300", "--max-panels=600",
                         "--tolerance=0.5", f"--out={f}", "--json")
    assert code == 0, err
    d = json.loads(out)
    ph = load_swimmer(f).physical
    assert (ph.length, ph.moment, ph.viscosity) == (1e-6, 1e-14, WATER_VISCOSITY_20C)
    assert ph.volume == pytest.approx(d["volume"] * 1e-18, rel=1e-14)
    # three unit spheres: 4 pi (1 um)^3, up to the mesh's discretisation (~0.5 %)
    assert ph.volume == pytest.approx(4 * math.pi * 1e-18, rel=1e-2)
    assert d["physical"]["length"] == 1e-6


@pytest.mark.parametrize("extra, fragment", [
    (["--length=1um"], "--length needs --moment"),
    (["--moment=1e-14A*m^2"], "go with --length"),
    (["--length=1Hz", "--moment=1e-14A*m^2"], "is not a length"),
])
def test_hydro_physical_bad_input(capsys, tmp_path, extra, fragment):
    f = tmp_path / "b.toml"
    code, out, err = run(capsys, "hydro", "beads", "--three-bead=90", "--panels=300",
                         "--max-panels=600", "--tolerance=0.5", f"--out={f}", *extra)
    assert code == 2 and err.count("\n") == 1 and fragment in err and not f.exists()


def _lab_stepout(tmp_path, ph):
    """The shipped synthetic step-out data of A (non-dimensional) written in lab units at
    three field strengths: f = Ma |m| B / (2 pi eta l^3)."""
    import numpy as np

    from symswim import problems

    text = (problems._resources.files(problems.__name__) / "data" / "stepout_A.csv").read_text()
    a = np.loadtxt(text.splitlines()[2:], delimiter=",")
    f = tmp_path / "stepout_lab.csv"
    lines = ["# stepout_A.csv in lab units", "cos_psi,frequency_Hz,field_mT"]
    for i, (c, Ma) in enumerate(a.tolist()):
        B = (2e-3, 5e-3, 8e-3)[i % 3]
        lines.append(f"{c!r},{ph.frequency(B, Ma)!r},{B * 1e3!r}")
    f.write_text("\n".join(lines) + "\n")
    return f


@pytest.mark.slow
def test_identify_in_lab_units_matches_the_nondimensional_fit(capsys, tmp_path):
    ph = Physical(length=2e-5, moment=1e-12)
    f = _lab_stepout(tmp_path, ph)
    code, out, err = run(capsys, "identify", "--stepout", str(f), "--length=20um",
                         "--moment=3e-12A*m^2", "--no-profile", "--json")
    assert code == 0, err
    d = json.loads(out)
    code, out0, _ = run(capsys, "identify", "--stepout", "problems/data/stepout_A.csv",
                        "--no-profile", "--json")
    d0 = json.loads(out0)
    # a 3x wrong moment rescales the non-dimensional sigmas by 1/3 ...
    assert d["sigma1"] == pytest.approx(d0["sigma1"] / 3, rel=1e-5)
    # ... and leaves the SI rate per field unchanged: sigma1 |m| / (eta l^3) [rad/(s T)]
    k = 1e-12 / (1.0016e-3 * (2e-5) ** 3)
    assert d["sigma1_rad_per_s_per_T"] == pytest.approx(d0["sigma1"] * k, rel=1e-5)
    assert d["sigma2_rad_per_s_per_T"] == pytest.approx(d0["sigma2"] * k, rel=1e-5)
    assert d["max_stepout_frequency_Hz_per_mT"] == pytest.approx(
        d0["sigma1"] * k / (2 * math.pi) * 1e-3, rel=1e-5)


@pytest.mark.parametrize("extra, fragment", [
    (["--length=20um"], "need --length and --moment"),
    (["--physical=A"], "has no [physical] table"),
    (["--physical=A", "--length=20um"], "not both"),
])
def test_identify_lab_bad_input(capsys, tmp_path, extra, fragment):
    f = _lab_stepout(tmp_path, Physical(length=2e-5, moment=1e-12))
    code, out, err = run(capsys, "identify", "--stepout", str(f), *extra)
    assert code == 2 and err.count("\n") == 1 and fragment in err


def test_identify_lab_file_needs_lab_columns(capsys, tmp_path):
    code, out, err = run(capsys, "identify", "--stepout", "problems/data/stepout_A.csv",
                         "--length=20um", "--moment=1e-12A*m^2")
    assert code == 2 and "needs a column frequency_Hz" in err and err.count("\n") == 1


def test_basins_with_field_and_frequency(capsys, a_phys_file):
    code, out, err = run(capsys, "basins", a_phys_file, "--field=5mT", "--frequency=2Hz",
                         "--cos-psi=0.01", "--n=4", "--t-end=2000", "--json")
    assert code == 0, err
    d = json.loads(out)
    sc = load_swimmer(a_phys_file).physical.scaling(5e-3)
    assert d["frequency_Hz"] == pytest.approx(2.0) and len(d["stable_speeds_m_per_s"]) == 2
    assert d["Ma"] == pytest.approx(load_swimmer(a_phys_file).physical.mason(5e-3, 2.0))
    assert min(d["stable_speeds_m_per_s"]) > 0 and sc.velocity > 0


@pytest.mark.parametrize("cmd", [
    ["simulate", "--q0=0,0,0,1", "--t-end=10"], ["basins", "--n=2"],
    ["chart", "--plot=/tmp/never_written.png"],
])
def test_driving_options_everywhere_need_physical_data(capsys, cmd):
    code, out, err = run(capsys, cmd[0], "A", "--field=5mT", "--frequency=2Hz",
                         "--cos-psi=0", *cmd[1:])
    assert code == 2 and out == "" and err.count("\n") == 1 and "[physical]" in err


@pytest.mark.parametrize("text", ["1 Hz/rad", "1 rad**2/s", "1 sr/s", "1 Hz*sr"])
def test_frequency_with_an_angle_power_other_than_one_is_refused(text):
    # issue 32: pint takes the radian as dimensionless, so these were read as 1/(2 pi) Hz
    with pytest.raises(InputError, match="carries an angle to the power"):
        parse_quantity(text, "frequency")


@pytest.mark.parametrize("text, dimension", [("5 mT*rad", "field"), ("1 um/rad", "length"),
                                             ("1 s*deg", "time")])
def test_angles_in_other_dimensions_are_refused(text, dimension):
    with pytest.raises(InputError, match="angle to the power"):
        parse_quantity(text, dimension)


def test_angle_rates_are_cycles_over_two_pi():
    # one turn per second in four spellings is 1 Hz; 2 pi rad/s^2 is 1 Hz/s (was 2 pi Hz/s)
    for text in ("1 Hz", "6.283185307179586 rad/s", "360 deg/s", "60 rpm"):
        assert parse_quantity(text, "frequency") == pytest.approx(1.0, rel=1e-12)
    assert parse_quantity("6.283185307179586 rad/s^2", "frequency_rate") == \
        pytest.approx(1.0, rel=1e-12)
