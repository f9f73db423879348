"""Sweep configuration files (TOML): the documented schema, 2-D and zipped axes,
relative paths, and errors that point at the offending line with a suggestion."""

from __future__ import annotations

import textwrap
from typing import ClassVar

import numpy as np
import pytest
from sweep_doubles import AnalyticRecipe

from modesim.errors import ModesimError
from modesim.sweep.config import load_config, parse_config, plan_job
from modesim.sweep.engine import evaluate

TWO_D = textwrap.dedent(
    """\
    # a 2-D sweep with a zipped axis
    layout = "../layouts/cavity.kat"
    maxtem = 3
    outputs = ["P", "S"]
    chunk_size = 5

    [overrides]
    "v" = 0.5

    [[axes]]
    param = "a.x"
    start = -1.0
    stop = 1.0
    steps = 4
    units = "m"

    [[axes]]
    name = "yz"
    steps = 2
    scale = "log"
    zip = [{ param = "b.y", start = 1.0, stop = 100.0 },
           { param = "c.z", values = [7.0, 8.0, 9.0], scale = "lin" }]
    """
)


class FakeModel:
    """Stands in for a built Model in plan_job: a var 'v', nominal 'a.x' = 1."""

    program = None
    components: ClassVar[dict] = {}
    detectors: ClassVar[dict] = {}
    gauss: ClassVar[dict] = {}
    variables: ClassVar[dict] = {"v": 0.5, "a.x": 1.0}
    lambda0 = 1064e-9

    class modes:
        maxtem = 2

    def with_overrides(self, overrides):
        for k in overrides:
            if k not in ("v", "a.x", "b.y", "c.z"):
                raise ModesimError.at(f"unknown parameter '{k}'", None, "did you mean 'a.x'?")
        return self

    def parameter_value(self, target):
        if target not in self.variables:
            raise ModesimError.at(f"unknown parameter '{target}'", None, "did you mean 'a.x'?")
        return self.variables[target]

    def parameter_unit(self, target):
        return ""


def fake_parse(text, filename):
    return FakeModel()


def write(tmp_path, text, name="sweep.toml"):
    d = tmp_path / "sweeps"
    d.mkdir(exist_ok=True)
    (tmp_path / "layouts").mkdir(exist_ok=True)
    (tmp_path / "layouts" / "cavity.kat").write_text("# layout\n")
    p = d / name
    p.write_text(text)
    return p


def test_two_d_config_with_zipped_axis_is_read_as_documented(tmp_path):
    cfg = load_config(write(tmp_path, TWO_D))
    assert cfg.layout_path == str(tmp_path / "layouts" / "cavity.kat")
    assert cfg.maxtem == 3 and cfg.keep == ("P", "S") and cfg.chunk_size == 5
    assert cfg.overrides == {"v": 0.5}
    x, yz = cfg.axes
    assert x.name == "a.x" and x.members[0].steps == 4 and x.members[0].units == "m"
    assert yz.name == "yz" and [m.param for m in yz.members] == ["b.y", "c.z"]
    np.testing.assert_allclose(yz.members[0].resolve_values(), [1.0, 10.0, 100.0], rtol=1e-15)
    assert yz.members[0].scale == "log" and yz.members[1].scale == "lin"


def test_planned_two_d_sweep_runs_over_the_outer_product(tmp_path):
    cfg = load_config(write(tmp_path, TWO_D))
    job = plan_job(cfg, command="modesim sweep sweep.toml", parse=fake_parse)
    assert job.grid.shape == (5, 3) and job.chunk_size == 5
    assert job.meta.maxtem == 3 and job.meta.overrides == {"v": 0.5}
    assert job.meta.layout == "# layout\n" and job.config == TWO_D
    assert job.recipe.layout == "# layout\n" and job.recipe.maxtem == 3
    assert job.recipe.overrides == (("v", 0.5),)
    from dataclasses import replace

    result = evaluate(replace(job, recipe=AnalyticRecipe()))
    x = np.linspace(-1.0, 1.0, 5)[:, None]
    y = np.array([1.0, 10.0, 100.0])[None, :]
    np.testing.assert_allclose(result["P"], x**2 + y, rtol=1e-15)
    assert result.names == ("P", "S.I", "S.Q")
    assert result.axes[1].members[1].param == "c.z"


def test_config_without_axes_runs_the_layouts_analysis(tmp_path):
    cfg = load_config(write(tmp_path, 'layout = "../layouts/cavity.kat"\n'))
    assert cfg.axes is None and cfg.keep is None and cfg.maxtem is None


def _error(tmp_path, text):
    with pytest.raises(ModesimError) as err:
        load_config(write(tmp_path, text))
    return err.value


def test_unknown_keys_are_pointed_at_with_a_suggestion(tmp_path):
    text = (
        'layout = "x.kat"\nmaxtme = 3\n\n[[axes]]\nparam = "a.x"\nstart = 0\nstop = 1\nstesp = 3\n'
    )
    err = _error(tmp_path, text)
    msgs = [(d.message, d.pos.line if d.pos else None, d.suggestion) for d in err.diagnostics]
    assert ("unknown key 'maxtme' in a sweep configuration", 2, "did you mean 'maxtem'?") in msgs
    assert any("'stesp'" in m and line == 8 and s == "did you mean 'steps'?" for m, line, s in msgs)
    text_out = err.format()
    assert "sweep.toml:2:1" in text_out and "^^^^^^" in text_out


@pytest.mark.parametrize(
    "body, message, line",
    [
        ("maxtem = 3\n", "needs 'layout'", None),
        ('layout = "x.kat"\n[[axes]]\nparam = "a.x"\nstart = 0\nstop = 1\n', "missing steps", 3),
        ('layout = "x.kat"\n[[axes]]\nparam = "a.x"\nvalues = []\n', "non-empty list", 4),
        (
            'layout = "x.kat"\n[[axes]]\nparam = "a.x"\nvalues = [1]\nstart = 0\n',
            "not both",
            4,
        ),
        (
            'layout = "x.kat"\n[[axes]]\nparam = "a.x"\nstart = 0\nstop = 1\nsteps = 0\n',
            "steps must be a whole number >= 1",
            6,
        ),
        (
            'layout = "x.kat"\n[[axes]]\nparam = "a.x"\nstart = -1\nstop = 1\nsteps = 2\n'
            'scale = "log"\n',
            "log range",
            4,
        ),
        (
            'layout = "x.kat"\n[[axes]]\nsteps = 2\n'
            'zip = [{param = "a", start = 0, stop = 1}, {param = "b", values = [1, 2]}]\n',
            "same number of points",
            4,
        ),
        (
            'layout = "x.kat"\n[[axes]]\nparam = "a"\nvalues = [1]\n[[axes]]\nparam = "a"\n'
            "values = [2]\n",
            "swept by two axes",
            6,
        ),
        (
            'layout = "x.kat"\n[[axes]]\nname = "outputs"\nparam = "a"\nvalues = [1]\n',
            "cannot name",
            2,
        ),
        ('layout = "x.kat"\nlayout = "y"\n', "invalid TOML", 2),
        ('layout = "x.kat"\ncheckpoint_interval = -1\n', "checkpoint_interval must be", 2),
    ],
)
def test_schema_errors_name_the_problem_and_line(tmp_path, body, message, line):
    err = _error(tmp_path, body)
    hit = [d for d in err.diagnostics if message in d.message]
    assert hit, [d.message for d in err.diagnostics]
    if line is not None:
        assert hit[0].pos is not None and hit[0].pos.line == line


def test_missing_layout_and_unknown_parameter_point_into_the_config(tmp_path):
    cfg = load_config(write(tmp_path, 'layout = "../nowhere.kat"\n'))
    with pytest.raises(ModesimError, match="not found") as err:
        plan_job(cfg, command="x", parse=fake_parse)
    assert err.value.diagnostics[0].pos.line == 1
    text = 'layout = "../layouts/cavity.kat"\n[[axes]]\nparam = "q.q"\nvalues = [1.0]\n'
    cfg = load_config(write(tmp_path, text))
    with pytest.raises(ModesimError, match=r"unknown parameter 'q\.q'") as err:
        plan_job(cfg, command="x", parse=fake_parse)
    assert err.value.diagnostics[0].pos.line == 3
    assert "sweep.toml:3" in err.value.format()


def test_parse_config_accepts_already_parsed_data():
    cfg = parse_config(
        {"layout": "a.kat", "axes": [{"param": "v", "values": [1, 2]}]}, "", "c.toml"
    )
    assert cfg.axes[0].members[0].values == (1.0, 2.0)


def test_bad_override_points_at_its_line(tmp_path):
    text = 'layout = "../layouts/cavity.kat"\n\n[overrides]\n"v" = 1.0\n"zz" = 2.0\n'
    cfg = load_config(write(tmp_path, text))
    assert cfg.override_pos["zz"].line == 5
    with pytest.raises(ModesimError, match="unknown parameter 'zz'") as err:
        plan_job(cfg, command="x", parse=fake_parse)
    assert err.value.diagnostics[0].pos.line == 5
    assert '"zz" = 2.0' in err.value.format()
