"""The distribution: ``import rodsleeve`` registers the envs and names the entry points,
``gymnasium.make("rodsleeve:...")`` works in a fresh process, the packaging metadata (SPDX
license, LICENSE file, authors, URLs, classifiers, the ``video`` extra), the packages'
origins (generic names: shadowing detected)."""

import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _py(code):
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_gymnasium_make_with_the_distribution_name_in_a_fresh_process():
    out = _py("import gymnasium, sys; env = gymnasium.make('rodsleeve:RodSleeve/Tilt-v0', "
              "model='quasistatic'); obs, _ = env.reset(seed=0); "
              "print(env.spec.id, obs.dtype, 'rodsleeve' in sys.modules)")
    assert out == "RodSleeve/Tilt-v0 float32 True"


def test_import_rodsleeve_is_light_and_names_the_entry_points():
    out = _py("import sys, rodsleeve; print(sorted(m for m in ('numba', 'torch', "
              "'matplotlib', 'stable_baselines3') if m in sys.modules))")
    assert out == "[]"
    import rodsleeve
    import rodsleeve_cli
    from dynamics.equilibrium import alpha_max

    assert rodsleeve.alpha_max is alpha_max and rodsleeve.main is rodsleeve_cli.main
    assert rodsleeve.ENV_IDS == ("RodSleeve/Restabilize-v0", "RodSleeve/Tilt-v0",
                                 "RodSleeve/Track-v0")
    assert set(rodsleeve.__all__) <= set(dir(rodsleeve))
    with pytest.raises(AttributeError):
        rodsleeve.no_such_name  # noqa: B018
    assert rodsleeve.__version__ == rodsleeve_cli._version()


def test_check_packages_finds_this_projects_packages_and_a_shadow(tmp_path):
    import rodsleeve

    assert all(ours for _, ours in rodsleeve.check_packages().values())
    (tmp_path / "envs").mkdir()
    (tmp_path / "envs" / "__init__.py").write_text("")
    # another project's `envs` earlier on sys.path than this one's
    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); import rodsleeve; "
            f"sys.path.insert(0, {str(tmp_path)!r}); sys.modules.pop('envs'); "
            "print(rodsleeve.check_packages()['envs'][1])")
    assert _py(code) == "False"


def test_packaging_metadata():
    tomllib = pytest.importorskip("tomllib")
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    project = meta["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]
    assert "MIT License" in (ROOT / "LICENSE").read_text()
    assert project["authors"] and project["urls"] and len(project["classifiers"]) >= 5
    assert not any(c.startswith("License ::") for c in project["classifiers"])  # SPDX only
    assert any(r.startswith("moviepy") for r in project["optional-dependencies"]["video"])
    packages = meta["tool"]["setuptools"]["packages"]
    assert {"benchmarks", "dynamics", "envs", "rodsleeve", "training"} <= set(packages)
    assert meta["project"]["scripts"]["rodsleeve"] == "rodsleeve_cli:main"


#: What each package may import of the project (docs/architecture.md, "Packages").
ALLOWED = {
    "dynamics": set(),
    "envs": {"dynamics"},
    "training": {"dynamics", "envs"},
    "benchmarks": {"dynamics", "envs"},
    "rodsleeve": {"envs", "dynamics", "rodsleeve_cli"},
}
#: Known breaks of the rules, for the lead to remove. The test fails once one is fixed, so
#: that this set is emptied with it (envs/policies.best_policy, which imported training, was
#: removed: the demo's copy is training/cli_demo.py).
KNOWN = set()


def test_packages_import_only_the_layers_below():
    import ast

    found = set()
    for pkg, allowed in ALLOWED.items():
        for f in sorted((ROOT / pkg).glob("*.py")):
            for node in ast.walk(ast.parse(f.read_text())):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                for n in names:
                    top = n.split(".")[0]
                    if top in set(ALLOWED) | {"rodsleeve_cli"} and top != pkg \
                            and top not in allowed:
                        found.add((f"{pkg}/{f.name}", top))
    assert found == KNOWN
