"""The oracle's command line: JSON contracts, tables, plots and bad input (exit 2)."""

import json
import math
import subprocess
import sys

import pytest

from dynamics.equilibrium import alpha_max, equilibria, loading_path
from rodsleeve_cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_alpha_max_json(capsys):
    rc, out, _ = run(capsys, "alpha-max", "--q", "0.3", "--json")
    d = json.loads(out)
    assert rc == 0 and {"q", "alpha_max_deg", "max_deflection"} <= d.keys()
    assert d["alpha_max_deg"] == pytest.approx(alpha_max(0.3).alpha_max_deg, abs=1e-12)


def test_path_json_contract(capsys):
    rc, out, _ = run(capsys, "path", "--q", "0.3", "--alpha-deg", "20", "--points", "50",
                     "--json")
    d = json.loads(out)
    assert rc == 0
    for key in ("q", "alpha_deg", "restabilizes", "p", "theta_l", "u1", "u2", "l_eq", "stable"):
        assert key in d
    assert d["restabilizes"] is True and len(d["p"]) == 50
    assert all(b >= a for a, b in zip(d["p"], d["p"][1:]))
    ref = loading_path(0.3, math.radians(20), 50)
    assert d["u2"] == pytest.approx(list(ref.u2), abs=1e-14)
    assert all(isinstance(s, bool) for s in d["stable"])


def test_equilibria_json_contract(capsys):
    rc, out, _ = run(capsys, "equilibria", "--q", "0.7", "--alpha-deg", "5.49", "--p", "0.29",
                     "--json")
    d = json.loads(out)
    assert rc == 0 and len(d["equilibria"]) == 3
    ref = equilibria(0.7, math.radians(5.49), 0.29)
    for e, r in zip(d["equilibria"], ref):
        assert {"theta_l", "u1", "u2", "l_eq", "F_c", "omega2", "stable"} <= e.keys()
        assert len(e["omega2"]) == 3 and e["stable"] == r.stable
        assert e["l_eq"] + e["F_c"] == pytest.approx(0.29 * math.cos(math.radians(5.49)), abs=1e-12)
    assert [e["stable"] for e in d["equilibria"]] == [True, False, True]


def test_readable_tables(capsys):
    rc, out, _ = run(capsys, "equilibria", "--q", "0.3", "--alpha-deg", "20", "--p", "0.5")
    assert rc == 0 and "theta_l" in out and "stable" in out
    rc, out, _ = run(capsys, "path", "--q", "0.3", "--alpha-deg", "35", "--points", "40")
    assert rc == 0 and "does not restabilize" in out and "event ejection" in out


def test_map_writes_png_and_json(tmp_path, capsys):
    png, js = tmp_path / "m.png", tmp_path / "m.json"
    rc, out, _ = run(capsys, "map", "--q-points", "20", "--alpha-points", "20", "--plot", str(png),
                     "--out-json", str(js))
    assert rc == 0 and png.stat().st_size > 5000
    d = json.loads(js.read_text())
    assert len(d["alpha_max_deg"]) == 20 and len(d["restabilizes"]) == 20


def test_path_plot(tmp_path, capsys):
    png = tmp_path / "p.png"
    rc, _, _ = run(capsys, "path", "--q", "0.45", "--alpha-deg", "20", "--points", "60",
                   "--plot", str(png))
    assert rc == 0 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("argv,name", [
    (["alpha-max", "--q", "-1"], "q"),
    (["alpha-max", "--q", "nan"], "q"),
    (["path", "--q", "0.3", "--alpha-deg", "95"], "alpha_deg"),
    (["path", "--q", "0.3", "--alpha-deg", "-1"], "alpha_deg"),
    (["equilibria", "--q", "0.3", "--alpha-deg", "20", "--p", "-0.1"], "p"),
    (["equilibria", "--q", "0.3", "--alpha-deg", "20", "--p", "0.1", "--lhat", "-1"], "lhat"),
    (["equilibria", "--q", "inf", "--alpha-deg", "20", "--p", "0.1"], "q"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, name):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"{name} = " in lines[0] and "allowed" in lines[0]


def test_console_script_subprocess():
    r = subprocess.run([sys.executable, "-m", "rodsleeve_cli", "alpha-max", "--q", "0.7", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["alpha_max_deg"] == pytest.approx(5.4994, abs=1e-3)
    r = subprocess.run([sys.executable, "-m", "rodsleeve_cli", "alpha-max", "--q", "0"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1


def test_figures_command_writes_every_paper_figure(tmp_path, capsys):
    rc, out, _ = run(capsys, "figures", "--out", str(tmp_path), "--json")
    files = json.loads(out)["figures"]
    assert rc == 0 and len(files) == 7
    for f in files:
        data = open(f, "rb").read()
        assert data[:4] == b"\x89PNG" and 5_000 < len(data) < 300_000
