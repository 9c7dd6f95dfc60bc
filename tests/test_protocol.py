"""Field protocols: export (phase continuity, |B|, the header), playback of a lab-frame field
log checked against the rotating-frame dynamics, a designed transition of A played back, and
one-line errors for bad files and options."""

import json
import math

import numpy as np
import pytest

from symswim import dynamics as dy
from symswim import load_swimmer
from symswim import protocol as pr
from symswim.cli import main
from symswim.errors import InputError
from symswim.swimmer import Physical

PHYS = Physical(length=2e-5, moment=1e-12)  # illustrative data for the paper's swimmer A
B0, F0, CP0 = 5e-3, 2.0, 0.01


@pytest.fixture(scope="module")
def sw():
    return load_swimmer("A").with_physical(PHYS)


@pytest.fixture(scope="module")
def sw_file(sw, tmp_path_factory):
    return str(sw.save(tmp_path_factory.mktemp("sw") / "A_phys.toml"))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _qdist(p, q):
    return min(np.linalg.norm(np.asarray(p) - q), np.linalg.norm(np.asarray(p) + q))


# -- export --------------------------------------------------------------------------------
def test_constant_protocol_is_the_rotating_field():
    p = pr.constant(PHYS, field=B0, frequency=F0, cos_psi=CP0, duration=1.0, sample_rate=1000)
    assert p.t.size == 1001 and p.t[-1] == 1.0
    assert np.allclose(p.magnitude, B0, rtol=1e-15)
    assert np.allclose(p.cos_psi, CP0, rtol=1e-13)
    # phase = 2 pi f t exactly, starting along +x
    assert np.allclose(p.phase, 2 * math.pi * F0 * p.t, rtol=0, atol=1e-12)
    assert p.B[0, 1] == 0 and p.B[0, 0] > 0


def test_schedule_phase_is_continuous_across_frequency_changes():
    tc = PHYS.scaling(B0).time
    t = np.array([0.0, 100.0, 250.0, 400.0])          # units t_c
    Ma = np.array([0.01, 0.03, 0.0])
    cp = np.array([0.0, 0.1, -0.1])
    p = pr.from_schedule(PHYS, t=t, Ma=Ma, cos_psi=cp, field=B0, sample_rate=2000)
    # independent phase: the integral of Ma dt (non-dimensional) = integral of alpha dt
    tau = p.t / tc
    expected = np.interp(tau, t, np.concatenate([[0], np.cumsum(Ma * np.diff(t))]))
    assert np.allclose(p.phase, expected, atol=1e-9)
    # no jump of B at the switching times: the sample-to-sample change stays small
    step = np.linalg.norm(np.diff(p.B, axis=0), axis=1)
    assert step.max() < 2 * B0 * math.sin(0.5 * 2 * math.pi * PHYS.frequency(B0, 0.03) / 2000) \
        + B0 * 0.2  # rotation per sample + the jump of cos psi (0.1 -> -0.1: 0.2 B)


def test_csv_round_trip_is_lossless(tmp_path):
    p = pr.constant(PHYS, field=B0, frequency=F0, cos_psi=CP0, duration=0.05,
                    sample_rate=1000, metadata={"swimmer": "A"})
    f = p.save(tmp_path / "p.csv")
    text = f.read_text()
    assert text.splitlines()[0].startswith("#")
    assert "t_s,Bx_T,By_T,Bz_T" in text.splitlines()
    q = pr.read_protocol(f)
    assert np.array_equal(q.t, p.t) and np.array_equal(q.B, p.B)
    assert q.metadata["swimmer"] == "A"


@pytest.mark.parametrize("text, fragment", [
    ("1,2,3,4\n", "expected the header"),
    ("# only a comment\n", "no header"),
    ("t_s,Bx_T,By_T,Bz_T\n0,0,0,0.001\n", "at least 2 samples"),
    ("t_s,Bx_T,By_T,Bz_T\n0,0,0,0.001\n1,0,0\n", "expected 4 numbers"),
    ("t_s,Bx_T,By_T,Bz_T\n0,0,0,0.001\n1,x,0,0\n", "expected 4 numbers"),
    ("t_s,Bx_T,By_T,Bz_T\n0,0,0,0.001\n1,nan,0,0\n", "non-finite"),
    ("t_s,Bx_T,By_T,Bz_T\n0,0,0,0.001\n0,0,0,0.001\n", "increase strictly"),
])
def test_bad_protocol_files_are_one_line(tmp_path, capsys, sw_file, text, fragment):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(InputError, match=fragment):
        pr.read_protocol(f)
    code, out, err = run(capsys, "protocol", "simulate", str(f), sw_file)
    assert code == 2 and out == "" and err.count("\n") == 1 and fragment in err


# -- playback: lab-frame integration vs the rotating-frame dynamics -------------------------
def test_playback_matches_rotating_frame_dynamics(sw):
    """The lab-frame ODE (R' = R [omega]x, omega = P R^T b(t)) on a constant rotating field is
    the rotating-frame model of symswim.dynamics; the polar interpolation between samples is
    exact for a uniformly rotating field, so only the integrators' tolerances remain."""
    tc = PHYS.scaling(B0).time
    Ma = PHYS.mason(B0, F0)
    q0 = np.array([0.1, 0.2, 0.3, 0.9]) / np.linalg.norm([0.1, 0.2, 0.3, 0.9])
    T = 300.0
    sim = dy.simulate(sw, q0, Ma=Ma, cos_psi=CP0, t_end=T, rtol=1e-11, atol=1e-13)
    errs = []
    for rate in (100, 1000):
        p = pr.constant(PHYS, field=B0, frequency=F0, cos_psi=CP0, duration=T * tc,
                        sample_rate=rate)
        r = pr.play(p, sw, q0=q0)
        errs.append(_qdist(r.q_final, sim.q_final))
        assert np.allclose(r.x_final_m / PHYS.length, sim.x_final, atol=1e-5)
    assert max(errs) < 1e-7  # even at 100 Hz: 50 samples per turn of the 2 Hz field


def test_playback_settles_on_the_equilibrium_and_its_speed(sw):
    p = pr.constant(PHYS, field=B0, frequency=F0, cos_psi=CP0, duration=5.0, sample_rate=1000)
    r = pr.play(p, sw, q0=[0, 0, 0, 1])
    assert r.converged_to is not None
    e = r.equilibria.stable[r.converged_to]
    assert r.Ma == pytest.approx(PHYS.mason(B0, F0), rel=1e-9)
    assert r.speed_m_per_s == pytest.approx(e.v_ax * PHYS.scaling(B0).velocity, rel=1e-3)


def test_playback_needs_physical_data():
    p = pr.constant(PHYS, field=B0, frequency=F0, cos_psi=CP0, duration=0.1, sample_rate=1000)
    with pytest.raises(InputError, match=r"\[physical\]"):
        pr.play(p, load_swimmer("A"))


# -- a designed transition of A, exported and played back ----------------------------------
@pytest.fixture(scope="module")
def transition_files(sw_file, tmp_path_factory):
    d = tmp_path_factory.mktemp("tr")
    out = d / "T.csv"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["transition", sw_file, "--Ma=0.015", "--field=5mT", "--cos-psi=0.01",
                     "--to", "faster", "--Ma-bounds=0,0.0333", "--cos-psi-bounds=-0.16,0.16",
                     "--N=20", "--no-retry", "--protocol", str(out), "--hold=3s", "--json"])
    assert code == 0
    return out, json.loads(buf.getvalue())


@pytest.mark.slow
def test_transition_protocol_has_the_designed_field(transition_files):
    out, d = transition_files
    assert {"q_source", "q_target", "v_ax_source", "v_ax_target", "T_s", "t_s",
            "frequency_Hz", "protocol"} <= set(d)
    p = pr.read_protocol(out)
    tc = PHYS.scaling(B0).time
    assert np.allclose(p.magnitude, B0, rtol=1e-14)
    assert p.duration == pytest.approx(d["T"] * tc + 3.0, rel=1e-12)
    # the design (non-dimensional): Ma, cos psi on [t_k, t_k+1), then the hold at (Ma0, cp0)
    t = np.append(d["t"], d["t"][-1] + 3.0 / tc)
    Ma = np.append(d["Ma"], d["Ma0"])
    cp = np.append(d["cos_psi"], d["cos_psi0"])
    tau = p.t / tc
    k = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, Ma.size - 1)
    assert np.allclose(p.cos_psi, cp[k], atol=1e-12)
    phase = np.interp(tau, t, np.concatenate([[0], np.cumsum(Ma * np.diff(t))]))
    assert np.allclose(p.phase, phase, atol=1e-8)
    assert d["T_s"] == pytest.approx(d["T"] * tc, rel=1e-12)
    assert np.allclose(d["frequency_Hz"], [PHYS.frequency(B0, m) for m in d["Ma"]])


@pytest.mark.slow
def test_transition_protocol_played_back_lands_on_the_faster_branch(capsys, transition_files,
                                                                    sw_file):
    out, d = transition_files
    code, o, err = run(capsys, "protocol", "simulate", str(out), sw_file, "--json")
    assert code == 0, err
    r = json.loads(o)
    assert {"t_s", "q_final", "x_final_m", "converged_to", "speed_m_per_s"} <= set(r)
    assert r["converged_to"] is not None
    assert _qdist(r["stable_equilibria"][r["converged_to"]], np.array(d["q_target"])) < 1e-9
    assert abs(r["v_ax_converged"]) == pytest.approx(abs(d["v_ax_target"]), rel=1e-9)
    assert abs(r["speed_m_per_s"]) > 2 * abs(d["speed_source_m_per_s"])
    # without the transition (constant driving from the source) it stays on the slow branch
    p = pr.constant(PHYS, field=B0, frequency=PHYS.frequency(B0, 0.015), cos_psi=0.01,
                    duration=3.0, sample_rate=1000)
    stay = pr.play(p, load_swimmer(sw_file), q0=d["q_source"])
    assert _qdist(stay.equilibria.stable[stay.converged_to].quaternion,
                  np.array(d["q_source"])) < 1e-9


# -- command line --------------------------------------------------------------------------
def test_protocol_constant_cli(capsys, tmp_path, sw_file):
    f = tmp_path / "c.csv"
    code, out, err = run(capsys, "protocol", "constant", sw_file, "--field=5mT",
                         "--frequency=2Hz", "--cos-psi=0.01", "--duration=200ms",
                         "--sample-rate=2kHz", "--out", str(f), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["samples"] == 401 and d["Ma"] == pytest.approx(PHYS.mason(B0, F0))
    assert f.read_text().splitlines()[-402] == "t_s,Bx_T,By_T,Bz_T"


@pytest.mark.parametrize("extra, fragment", [
    (["--field=5", "--frequency=2Hz"], "exceeds rig"),   # 5 T > the rig's 12 mT
    (["--field=5mT", "--frequency=2Hz", "--duration=0s"], "positive"),
    (["--field=5mT", "--frequency=2 parsec"], "is not a frequency"),
    (["--field=5mT", "--frequency=2Hz", "--cos-psi=2"], "cos psi"),
    (["--field=5mT", "--frequency=2Hz", "--out=/nonexistent/dir/p.csv"], "does not exist"),
    (["--field=5mT", "--frequency=2Hz", "--rig=nosuch"], "no rig file"),
])
def test_protocol_constant_bad_input(capsys, tmp_path, sw_file, extra, fragment):
    args = {"--cos-psi": "--cos-psi=0", "--duration": "--duration=1s",
            "--out": f"--out={tmp_path / 'p.csv'}", "--rig": "--rig=helmholtz-12mT"}
    for a in extra:
        args[a.split("=")[0]] = a
    code, out, err = run(capsys, "protocol", "constant", sw_file, *args.values())
    assert code == 2 and out == "" and err.count("\n") == 1 and fragment in err
    assert not (tmp_path / "p.csv").exists()


def test_protocol_constant_needs_physical_data(capsys, tmp_path):
    code, out, err = run(capsys, "protocol", "constant", "A", "--field=5mT", "--frequency=2Hz",
                         "--cos-psi=0", "--duration=1s", f"--out={tmp_path / 'p.csv'}")
    assert code == 2 and "[physical]" in err and err.count("\n") == 1


def test_transition_protocol_needs_a_field(capsys, tmp_path, sw_file):
    code, out, err = run(capsys, "transition", sw_file, "--Ma=0.015", "--cos-psi=0.01",
                         "--to", "faster", f"--protocol={tmp_path / 'p.csv'}")
    assert code == 2 and "--protocol needs --field" in err and err.count("\n") == 1


def test_rig_limited_export_follows_the_same_trajectory(sw):
    """Derivation check of the reduced-field rule: in the time s = int |B| dt |m|/(eta l^3)
    the dynamics are the schedule's, so the frequency-limited protocol (lower field, longer
    intervals) ends in the same orientation and at the same place as the unlimited one."""
    t, Ma, cp = [0.0, 150.0, 300.0, 450.0], [0.01, 0.03, 0.015], [0.0, 0.05, 0.01]
    f_max = PHYS.frequency(B0, 0.02)  # Ma_c = 0.02 at B0: the middle interval is too fast
    q0 = [0.1, 0.2, 0.3, 0.9]
    errs = []
    for rate in (2000, 8000):  # the switches fall between samples: error ~ 1/rate
        free = pr.from_schedule(PHYS, t=t, Ma=Ma, cos_psi=cp, field=B0, sample_rate=rate)
        lim = pr.from_schedule(PHYS, t=t, Ma=Ma, cos_psi=cp, field=B0, sample_rate=rate,
                               frequency_max=f_max)
        a, b = pr.play(free, sw, q0=q0), pr.play(lim, sw, q0=q0)
        errs.append(_qdist(a.q_final, b.q_final))
        assert np.allclose(a.x_final_m, b.x_final_m, rtol=0, atol=1e-4 * PHYS.length)
    assert errs[1] < 2e-5 and errs[1] < errs[0] / 2.5
    f = np.abs(np.diff(lim.phase) / np.diff(lim.t)) / (2 * math.pi)
    assert f.max() <= f_max * (1 + 1e-9) and lim.magnitude.max() == pytest.approx(B0)
    assert lim.magnitude.min() == pytest.approx(B0 * 0.02 / 0.03, rel=1e-12)
    tc = PHYS.scaling(B0).time
    assert lim.duration == pytest.approx((150 + 150 * 0.03 / 0.02 + 150) * tc, rel=1e-12)
    assert lim.phase[-1] == pytest.approx(free.phase[-1], abs=1e-9)  # same total turn


def test_transition_protocol_rig_checks_before_designing(capsys, tmp_path, sw_file):
    code, out, err = run(capsys, "transition", sw_file, "--Ma=0.015", "--field=50mT",
                         "--cos-psi=0.01", "--to", "faster", "--rig=helmholtz-12mT",
                         f"--protocol={tmp_path / 'p.csv'}")
    assert code == 2 and "exceeds rig" in err and err.count("\n") == 1
    assert not (tmp_path / "p.csv").exists()


def test_slew_warnings():
    from symswim.commands.protocol import slew_warnings
    from symswim.rig import Rig

    rig = Rig(field_max=0.012, frequency_max=100.0, sample_rate=1000.0, field_slew_max=1.0,
              frequency_slew_max=100.0)
    c = pr.constant(PHYS, field=B0, frequency=F0, cos_psi=CP0, duration=0.2, sample_rate=1000)
    assert slew_warnings(c, rig) == [] and slew_warnings(c, None) == []
    tc = PHYS.scaling(B0).time
    # the frequency jumps from 2 Hz to ~1 Hz within one sample: ~1 kHz/s > 100 Hz/s
    jump = pr.from_schedule(PHYS, t=[0, 0.1 / tc, 0.2 / tc], Ma=[PHYS.mason(B0, F0), 0.01],
                            cos_psi=[0.0, 0.0], field=B0, sample_rate=1000)
    w = slew_warnings(jump, rig)
    assert len(w) == 1 and "df/dt" in w[0]


def test_sample_rate_must_exceed_twice_the_field_frequency():
    # issue 32: at or below the Nyquist rate the samples alias (2 kHz at 1 kHz is a static
    # field, 2 Hz at 3 Hz plays back as 1 Hz the other way round)
    pr.check_sample_rate(4.000001, 2.0)
    pr.check_sample_rate(1.0, 0.0)                   # a static field needs no rate
    for rate in (4.0, 3.0, 0.5, 1e-3, 1e-300):
        with pytest.raises(InputError, match="Nyquist"):
            pr.check_sample_rate(rate, 2.0)
    with pytest.raises(InputError, match="not above twice the field frequency 2000 Hz"):
        pr.constant(PHYS, field=B0, frequency=2000.0, cos_psi=CP0, duration=0.1,
                    sample_rate=1000.0)
    # a schedule is checked at its highest frequency (here that of Ma = 0.03)
    f_hi = PHYS.frequency(B0, 0.03)
    with pytest.raises(InputError, match="Nyquist"):
        pr.from_schedule(PHYS, t=[0.0, 10.0, 20.0], Ma=[0.01, 0.03], cos_psi=[0.0, 0.0],
                         field=B0, sample_rate=1.9 * f_hi)
    p = pr.from_schedule(PHYS, t=[0.0, 10.0, 20.0], Ma=[0.01, 0.03], cos_psi=[0.0, 0.0],
                         field=B0, sample_rate=2.1 * f_hi)
    assert np.max(np.abs(np.diff(p.phase))) < math.pi  # fewer than half a turn per sample
