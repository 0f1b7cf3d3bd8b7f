"""A policy as a safeguard in the cell: it sees exactly the environment's observation, and
``run``, ``compare`` and ``falsify`` take ``policy:package.module:name`` (a bad one is one line,
exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fenceless.experiments.batch.settings import parse_set_option, split_safeguard_key
from fenceless.experiments.cli.main import main
from fenceless.experiments.episode import Episode, EpisodeConfig
from fenceless.experiments.scenarios.scenario import load_scenario
from tests.gym import toy_policies

gymnasium = pytest.importorskip("gymnasium")

import fenceless.gym  # noqa: E402, F401

pytestmark = pytest.mark.integration

RECORDING = "policy:tests.gym.toy_policies:Recording"
HALF = "policy:tests.gym.toy_policies:half_speed"


def test_the_policy_sees_exactly_the_environments_observation() -> None:
    """An episode run by a recording policy and the environment stepped with that policy's
    overrides give the same observation arrays, cycle by cycle (one builder for both)."""
    toy_policies.Recording.instances.clear()
    sc = load_scenario("default")
    cfg = EpisodeConfig(sc, safeguard=RECORDING, duration_s=0.3, seed=4, trace=False)
    with Episode(cfg) as ep:
        ep.reset()
        while not ep.done:
            ep.step()
    (policy,) = toy_policies.Recording.instances
    seen = policy.observations
    env = gymnasium.make("fenceless/Cell-v0", scenario="default", duration_s=0.3)
    obs, _ = env.reset(seed=4)
    mine = [obs]
    for i in range(len(seen) - 1):
        s = 1.0 - 0.25 * ((i + 1) % 4)  # what Recording returned for observation i
        obs, *_ = env.step(np.array([s], dtype=np.float32))
        mine.append(obs)
    env.close()
    assert len(seen) >= 29
    for a, b in zip(seen, mine, strict=True):
        assert a.keys() == b.keys()
        assert all(np.array_equal(a[k], b[k]) for k in a)


def test_run_takes_a_policy_and_records_its_reason(tmp_path: Path) -> None:
    """fenceless run --safeguard policy:...: the summary names the policy, every decision is
    the policy's."""
    out = tmp_path / "run"
    assert main(["run", "--safeguard", HALF, "--duration", "0.3", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["safeguard"] == HALF
    assert set(summary["decision_reasons"]) == {"policy"}
    assert summary["mean_override"] < 0.6


@pytest.mark.parametrize("command", ["run", "falsify"])
def test_an_unimportable_policy_is_one_line_exit_2(command, tmp_path, capsys) -> None:
    """A policy whose module cannot be imported: `fenceless: error: ...` naming the spec."""
    spec = "policy:no_such_module_here:act"
    argv = [command, "--safeguard", spec, "--out", str(tmp_path / "o")]
    if command == "falsify":
        argv += ["--budget", "2"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fenceless: error:") and "\n" not in err
    assert spec in err and "cannot import module 'no_such_module_here'" in err


def test_compare_runs_a_policy_beside_a_built_in(tmp_path: Path) -> None:
    """compare --safeguards ssm,policy:...: both rows in the results, the policy's episode in a
    valid folder; a --set of the policy's setting is parsed past the dots of its module."""
    out = tmp_path / "cmp"
    argv = ["compare", "--scenarios", "default", "--safeguards", f"ssm,{HALF}", "--seeds", "1"]
    argv += ["--duration", "0.3", "--workers", "1", "--no-render", "--out", str(out)]
    assert main(argv) == 0
    import pandas as pd

    table = pd.read_csv(out / "results.csv")
    assert set(table["safeguard"]) == {"ssm", HALF}
    row = table[table["safeguard"] == HALF].iloc[0]
    assert row["status"] == "ok" and ":" not in str(row["episode_id"])
    assert (out / str(row["episode_id"]) / "summary.json").is_file()


def test_a_policy_setting_is_split_after_the_module_path() -> None:
    """policy:a.b:fn.path_horizons_s -> (policy:a.b:fn, path_horizons_s)."""
    assert split_safeguard_key("policy:a.b:fn.path_horizons_s") == (
        "policy:a.b:fn",
        ".",
        "path_horizons_s",
    )
    assert split_safeguard_key("predictive.alpha") == ("predictive", ".", "alpha")
    g, key, values = parse_set_option(f"{HALF}.path_horizons_s=[0.5,1.0]")
    assert (g, key, values) == (HALF, "path_horizons_s", [(0.5, 1.0)])


def test_falsify_searches_against_a_policy(tmp_path: Path) -> None:
    """fenceless falsify --safeguard policy:... evaluates its budget."""
    out = tmp_path / "f"
    argv = ["falsify", "--safeguard", HALF, "--budget", "2", "--duration", "2", "--out", str(out)]
    assert main([*argv, "--workers", "1"]) == 0
    data = json.loads((out / "falsify.json").read_text())
    assert data["evaluations"] == 2 and data["safeguard"] == HALF
