"""Review of the oracle's command line (rodsleeve alpha-max | path | equilibria | map |
figures): each test failed before its fix."""

import json
import math
import os

import mpmath
import numpy as np
import pytest

from dynamics import _closed_form as cf
from dynamics.equilibrium import FAR_LIMIT_GAP, equilibria
from dynamics.params import spring_stiffness_from_q
from rodsleeve_cli import main


def run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def path_json(capsys, *argv):
    rc, out, err = run(capsys, "path", *argv, "--json")
    assert rc == 0, err
    return json.loads(out)


def one_line_error(capsys, *argv):
    rc, out, err = run(capsys, *argv)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# 1 ------------------------------------------------------------------ map grid sizes
@pytest.mark.parametrize("opt,name", [("--q-points", "q_points"), ("--alpha-points", "alpha_points")])
def test_map_with_one_grid_value_is_a_range_error_not_a_traceback(capsys, tmp_path, opt, name):
    line = one_line_error(capsys, "map", opt, "1", "--plot", str(tmp_path / "m.png"),
                          "--out-json", str(tmp_path / "m.json"))
    assert f"{name} = 1 is out of range" in line and "[2, 1000]" in line
    assert not list(tmp_path.iterdir())
    rc, out, _ = run(capsys, "map", "--help")
    assert out.count("in [2, 1000]") == 2


def test_map_with_two_by_two_grid_works(capsys, tmp_path):
    rc, _, err = run(capsys, "map", "--q-points", "2", "--alpha-points", "2",
                     "--plot", str(tmp_path / "m.png"), "--out-json", str(tmp_path / "m.json"))
    assert rc == 0, err


# 2 ------------------------------------------------------------------ q = 1, alpha = 0
def test_path_q_one_zero_tilt_bifurcates_at_the_fold_of_the_cubic(capsys):
    d = path_json(capsys, "--q", "1", "--alpha-deg", "0", "--points", "50")
    assert len(d["p"]) == 50 and all(math.isfinite(x) for x in d["p"] + d["u2"])
    kinds = [e["kind"] for e in d["events"]]
    assert kinds == ["bifurcation", "snap", "ejection"]
    # p (1 - p)^2 = 4 / (27 q) has its double root p = 1/3 at q = 1
    assert d["events"][0]["p"] == pytest.approx(1 / 3, abs=1e-12)
    assert d["l_eq"][-1] == pytest.approx(-0.5, abs=1e-10)
    # the bent part is made of equilibria
    k_hat = spring_stiffness_from_q(1.0)
    for th, p in zip(d["theta_l"][10:], d["p"][10:]):
        assert cf.load_residual(th, 0.0, k_hat, p) == pytest.approx(0.0, abs=1e-9)


# 3 ------------------------------------------------------------------ ejection near pi
def test_geometry_keeps_its_accuracy_as_theta_plus_alpha_tends_to_pi():
    mpmath.mp.dps = 80  # 1 - eta^2 ~ 1e-31: digits to spare
    for a_deg in (20.0, 60.0):
        alpha = math.radians(a_deg)
        for gap in (1e-10, 1e-13, 1e-15):
            th = (math.pi - alpha) - gap
            phi = mpmath.mpf(th) + mpmath.mpf(alpha)
            eta = mpmath.sin(phi / 2)
            m = mpmath.asin(mpmath.sin(mpmath.mpf(alpha) / 2) / eta)
            D = mpmath.ellipk(eta**2) - mpmath.ellipf(m, eta**2)
            assert cf.geometry(th, alpha)[4] == pytest.approx(float(D), rel=1e-14)
            assert cf.far_gap(th, alpha) == pytest.approx(float(mpmath.pi - phi), rel=1e-15)


def test_far_limit_state_is_the_closed_form_near_pi():
    """The eta -> 1 limit used past pi - theta_l - alpha = 1e-9 is the exact state there."""
    q, alpha = 0.3, math.radians(35)
    k_hat = spring_stiffness_from_q(q)
    th = (math.pi - alpha) - FAR_LIMIT_GAP
    p = cf.branch_loads(th, alpha, k_hat)[0]
    exact, limit = cf.tip_state(th, alpha, k_hat, p), cf.far_limit_state(alpha, k_hat, p)
    np.testing.assert_allclose(limit, exact, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("q,a_deg,lhat", [(50, 20, 0.5), (0.3, 35, 3), (0.3, 35, 5),
                                           (0.3, 35, 10), (0.3, 35, 100)])
def test_path_ends_with_ejection_at_l_eq_minus_lhat_and_matches_equilibria(capsys, q, a_deg, lhat):
    d = path_json(capsys, "--q", str(q), "--alpha-deg", str(a_deg), "--lhat", str(lhat),
                  "--points", "60", "--no-stability")
    assert len(d["p"]) == 60
    assert d["events"][-1]["kind"] == "ejection" and d["events"][-1]["index"] == 59
    assert d["l_eq"][-1] == pytest.approx(-lhat, rel=1e-9)
    alpha = math.radians(a_deg)
    p_ej = d["p"][-1]
    # just below the ejection load: the far equilibrium of the path, in the sleeve
    for i in (-2, -1):
        p = d["p"][i] * (1 - 1e-9)
        far = [e for e in equilibria(q, alpha, p, lhat, stability=False) if e.theta_l > 1.5]
        assert far, (p, lhat)
        e = max(far, key=lambda e: e.theta_l)
        assert e.l_eq > -lhat
        assert e.u1 == pytest.approx(d["u1"][i], rel=1e-6, abs=1e-9)
        assert e.u2 == pytest.approx(d["u2"][i], rel=1e-6, abs=1e-9)
    # above it, no far-branch equilibrium is left in the sleeve
    assert not [e for e in equilibria(q, alpha, p_ej * 1.01, lhat, stability=False)
                if e.theta_l > math.pi / 2 - alpha]


def test_reviewer_case_q50_ejects_near_half(capsys):
    d = path_json(capsys, "--q", "50", "--alpha-deg", "20")
    assert d["events"] and d["events"][-1]["kind"] == "ejection"
    assert d["events"][-1]["p"] == pytest.approx(0.5, rel=1e-9)
    assert d["stable"][-1] is True and d["success"] is True
    r = equilibria(50, math.radians(20), 0.4999, 0.5)
    assert any(e.stable for e in r)
    assert len(equilibria(50, math.radians(20), 0.6, 0.5, stability=False)) == 0


def test_stability_out_of_reach_is_reported_not_hidden(capsys):
    d = path_json(capsys, "--q", "0.3", "--alpha-deg", "35", "--lhat", "100", "--points", "8")
    assert d["status"] == 3 and d["success"] is False and "Stability not computed" in d["message"]
    assert None in d["stable"] and d["stable"][0] is True
    assert all((s is None) == (w is None) for s, w in zip(d["stable"], d["omega2_1"]))


# 4 ------------------------------------------------------------------ --lhat help
def test_lhat_help_says_it_moves_the_ejection(capsys):
    for cmd in ("path", "equilibria"):
        rc, out, _ = run(capsys, cmd, "--help")
        assert "dynamics only" not in out and "-lhat" in " ".join(out.split())
    e0 = path_json(capsys, "--q", "0.3", "--alpha-deg", "35", "--lhat", "0", "--no-stability")
    e5 = path_json(capsys, "--q", "0.3", "--alpha-deg", "35", "--lhat", "0.5", "--no-stability")
    assert e0["events"][-1]["p"] == pytest.approx(0.3966, abs=1e-4)
    assert e5["events"][-1]["p"] == pytest.approx(0.5651, abs=1e-4)


# 5, 6 ------------------------------------------------------------------ --points
def test_points_range_agrees_in_help_check_and_message(capsys):
    line = one_line_error(capsys, "path", "--q", "0.3", "--alpha-deg", "20", "--points", "3")
    assert line.startswith("rodsleeve path: points = 3 is out of range") and "[4, 10000]" in line
    rc, out, _ = run(capsys, "path", "--help")
    assert "[4, 10000]" in " ".join(out.split())


@pytest.mark.parametrize("q,a_deg,n", [(0.3, 27, 10), (2, 0, 4), (1.2, 0, 4), (1.2, 0, 5),
                                        (0.3, 20, 4), (0.45, 20, 7), (0.3, 35, 4), (1, 0, 4)])
def test_points_are_honoured_exactly(capsys, q, a_deg, n):
    d = path_json(capsys, "--q", str(q), "--alpha-deg", str(a_deg), "--points", str(n))
    assert len(d["p"]) == n and len(d["stable"]) == n
    assert all(0 <= e["index"] < n for e in d["events"])
    assert all(b >= a for a, b in zip(d["p"], d["p"][1:]))
    for e in d["events"]:
        assert d["p"][e["index"]] == pytest.approx(e["p"], rel=1e-9, abs=1e-12)


def test_too_few_points_for_a_path_of_three_pieces_names_the_option(capsys):
    # two snaps (q 0.7, 7.875 deg, lhat 3): three pieces need two points each
    line = one_line_error(capsys, "path", "--q", "0.7", "--alpha-deg", "7.875", "--lhat", "3",
                          "--points", "4", "--no-stability")
    assert line.startswith("rodsleeve path: --points = 4 is too few") and "at least 6" in line
    d = path_json(capsys, "--q", "0.7", "--alpha-deg", "7.875", "--lhat", "3", "--points", "6")
    assert len(d["p"]) == 6


# 7 ------------------------------------------------------------------ tiny tilt
@pytest.mark.parametrize("a_deg", [1e-12, 1e-11, 1e-6])
def test_fold_at_tiny_tilt_is_an_equilibrium(capsys, a_deg):
    d = path_json(capsys, "--q", "0.3", "--alpha-deg", str(a_deg), "--points", "5")
    fold = next(e for e in d["events"] if e["kind"] == "fold")
    i = fold["index"]
    assert d["u1"][i] == pytest.approx(-d["l_eq"][i], abs=1e-7)  # straight to 1e-7
    r = equilibria(0.3, math.radians(a_deg), d["p"][i], stability=False)
    e = min(r, key=lambda e: abs(e.theta_l - fold["theta_l"]))
    assert e.u1 == pytest.approx(d["u1"][i], abs=1e-7)
    assert e.l_eq == pytest.approx(d["l_eq"][i], abs=1e-12)
    k_hat = spring_stiffness_from_q(0.3)
    assert cf.fold_function(fold["theta_l"], math.radians(a_deg)) == pytest.approx(
        4 * k_hat / 27, rel=1e-12)


# 8 ------------------------------------------------------------------ messages
def test_map_alpha_max_deg_error_names_its_option(capsys):
    line = one_line_error(capsys, "map", "--alpha-max-deg", "90")
    assert "alpha_max_deg = 90 deg is out of range" in line and "[0, 90)" in line


def test_alpha_max_for_q_one_prints_none_and_json_null(capsys):
    rc, out, _ = run(capsys, "alpha-max", "--q", "1")
    assert rc == 0 and "nan" not in out and "none: no restabilization for q >= 1" in out
    rc, out, _ = run(capsys, "alpha-max", "--q", "1", "--json")
    d = json.loads(out)
    assert d["alpha_max_deg"] is None and d["max_deflection"] is None and d["status"] == 2
    assert d["restabilizes"] is False


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
def test_figures_to_an_uncreatable_folder_names_out(capsys):
    line = one_line_error(capsys, "figures", "--out", "/proc/figs")
    assert line.startswith("rodsleeve figures: out = '/proc/figs'") and "allowed" in line


def test_path_table_has_no_repeated_row(capsys):
    for n in ("5", "20", "21", "200"):
        rc, out, _ = run(capsys, "path", "--q", "0.3", "--alpha-deg", "20", "--points", n)
        rows = [r for r in out.splitlines()[2:] if not r.startswith("event")]
        assert rc == 0 and len(rows) == len(set(rows))
        assert rows[-1].split()[0] == "1.06418"  # ends at full insertion, once


@pytest.mark.parametrize("argv,name", [
    (["alpha-max", "--q", "-inf"], "q = -inf"),
    (["alpha-max", "--q", "-1e-3"], "q = -0.001"),
    (["path", "--q", "0.3", "--alpha-deg", "-1e-3"], "alpha_deg = -0.001"),
    (["equilibria", "--q", "0.3", "--alpha-deg", "20", "--p", "-inf"], "p = -inf"),
    (["equilibria", "--q", "0.3", "--alpha-deg", "20", "--p", "0.1", "--lhat", "-nan"], "lhat = nan"),
])
def test_values_with_a_leading_minus_reach_the_range_check(capsys, argv, name):
    line = one_line_error(capsys, *argv)
    assert name in line and "allowed" in line


def test_the_python_oracles_ranges_end_where_its_numbers_do():
    """q below 1e-12 (the largest deflection at alpha_max loses its sqrt(q) scaling: 2.48 lbar
    at 1e-50) and p above 1e5 (the far branch's root fails its own check at 1e6) are
    refused naming the parameter and the range, not answered wrongly."""
    import numpy as np

    from dynamics.equilibrium import P_MAX, Q_RANGE, alpha_max, equilibria

    with pytest.raises(ValueError, match=r"^q = 1e-13 is out of range; allowed: in \[1e-12, "):
        alpha_max(1e-13)
    with pytest.raises(ValueError, match=r"^p = 200000 is out of range; allowed: in \[0, 100000\]"):
        equilibria(30.0, 0.3, 2e5)
    lo = alpha_max(Q_RANGE[0]).max_deflection
    assert abs(lo / (4.9366e-7) - 1.0) < 1e-3     # the sqrt(q) law at the range's end
    assert len(equilibria(30.0, 0.3, P_MAX)) >= 1
    assert np.isfinite(lo)
