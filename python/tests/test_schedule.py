"""biped.schedule_walk: equal to `biped schedule-walk --json` to the last bit (the built-in
library and a schedule file, with noise and at touchdowns); bad input raises the tool's
message."""

import pytest

import biped
from conftest import ROOT, message
from test_walk import assert_same_walk

FORCED = ROOT / "presets/forced"


def assert_same_schedule(w, j):
    assert_same_walk(w, j)
    assert w.schedule == j["schedule"]
    assert w.noise == j.get("noise")


def test_forced_library_equals_cli(cli):
    w = biped.schedule_walk(hip_force=-30.0, steps=3, sample_dt=None)
    j = cli.json("schedule-walk", "--no-files", "--quiet", "--hip-force", "-30", "--steps", "3")
    assert_same_schedule(w, j)
    assert w.completed and isinstance(w, biped.Walk)
    s = w.schedule
    assert s["name"] == "forced" and len(s["switches"]) == 2
    assert s["gaits"][s["final_gait"]]["planned_force"] == -30.0
    assert abs(s["force_estimate_last_step_mean"] + 30.0) < 0.6
    # The walk's parameters are the library's gaits; it has no parameters file.
    assert [g["name"] for g in w.params] == [g["name"] for g in s["gaits"]]
    with pytest.raises(ValueError):
        w.params_toml()


def test_a_schedule_file_with_noise_at_touchdowns_equals_cli(cli, tmp_path):
    f = tmp_path / "two.toml"
    f.write_text(
        '[[gait]]\nparams = "robust-0.8"\nfrom = -10.0\n\n'
        f'[[gait]]\nparams = "{FORCED / "ilqr-robust-0.8-force-20.toml"}"\nto = -10.0\n'
    )
    args = ["--schedule", f, "--switch", "touchdown", "--steps", "2", "--hip-force", "-15",
            "--noise-q", "0.01,0.015,0.01", "--noise-dq", "0.3,0.2,0.12", "--noise-seed", "2",
            "--sample-dt", "0.004", "--hip-force-ramp", "0.2", "--band-sigmas", "2.5"]
    w = biped.schedule_walk(str(f), switch="touchdown", steps=2, hip_force=-15.0,
                            noise_q=[0.01, 0.015, 0.01], noise_dq=[0.3, 0.2, 0.12], noise_seed=2,
                            sample_dt=0.004, hip_force_ramp=0.2, band_sigmas=2.5)
    j = cli.json("schedule-walk", "--out", tmp_path / "out", "--quiet", *args)
    assert_same_schedule(w, j)
    assert w.stats["samples"] == j["stats"]["samples"]
    assert w.schedule["name"] == "two" and w.noise["seed"] == 2
    assert all(s["t"] == 0.0 for s in w.schedule["switches"])
    assert w.schedule["settings"]["sigmas"] == 2.5


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--steps", "0"], dict(steps=0)),
        (["--dwell", "0"], dict(dwell=0)),
        (["--schedule", "/no/such.toml"], dict(schedule="/no/such.toml")),
        (["--schedule", "presets/ilqr-vel-0.877-cycle.toml"],
         dict(schedule=str(ROOT / "presets/ilqr-vel-0.877-cycle.toml"))),
        (["--hip-force-ramp", "-1"], dict(hip_force_ramp=-1.0)),
        (["--band-sigmas", "-1"], dict(band_sigmas=-1.0)),
        (["--noise-q", "-0.1,0.1,0.1"], dict(noise_q=[-0.1, 0.1, 0.1])),
    ],
)
def test_bad_input_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.schedule_walk(**kwargs)
    got, want = message(e), cli.error("schedule-walk", "--no-files", "--quiet", *args)
    # A file named relative to the tool's working directory is named as given.
    assert got.replace(str(ROOT) + "/", "") == want


@pytest.mark.parametrize(
    "args, kwargs",
    [(["--controller", "lqr"], dict(controller="lqr")), (["--switch", "step"], dict(switch="step"))],
)
def test_bad_choice_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.schedule_walk(**kwargs)
    assert message(e).startswith(cli.error("schedule-walk", "--no-files", *args))
