"""Detection rates in the real cell (``fenceless coverage --detection``), on few placements.

The measurement keeps the fixtures, the robot's static parts and the sensor noise, so a nearest-
echo ranger's fixture echo masks everybody behind it while the scanners see nearly everyone.
"""

from __future__ import annotations

import json

import pytest

from fenceless.cell.sim.world import quiet_stdout
from fenceless.experiments.cli.main import main
from fenceless.experiments.coverage.detection import DetectionConfig, detection_rates

BODY_RADIUS_M = 0.25
"""At least the standing body's horizontal radius (0.231 m) [m]."""


@pytest.fixture(scope="module")
def rangers() -> dict:
    """predictive's eight rangers, 4 positions x 2 headings per 0.5 m band."""
    with quiet_stdout():
        return detection_rates(
            DetectionConfig("predictive", positions_per_band=4, headings_per_position=2, seed=3)
        )


def test_a_ranger_detects_nobody_behind_its_fixture_echo_and_everybody_well_in_front(rangers):
    """Every ranger: 0 detections in every band wholly beyond its fixture echo - margin + the
    body's radius, every placement detected in its first band; its echo is short (< 1.7 m)."""
    for name, v in rangers["sensors"].items():
        mask = v["reference_m"] - v["margin_m"]
        assert v["kind"] == "ultrasonic" and v["reference_m"] < 1.7, name
        beyond = [b for b in v["bands"] if b["from_m"] > mask + BODY_RADIUS_M and b["placements"]]
        assert len(beyond) >= 8, name  # most of its 7 m range
        assert all(b["detected"] == 0 for b in beyond), (name, beyond)
        first = v["bands"][0]
        assert first["placements"] > 0 and first["detected"] == first["placements"], name
        assert all(b["faults"] == 0 for b in v["bands"])


def test_scanners_detect_nearly_everyone_in_their_field_and_the_rate_is_seeded():
    """zones' three scanners: at least 90 % in every band out to 3.5 m; the same seed gives the
    same table."""
    config = DetectionConfig("zones", band_m=1.0, positions_per_band=4, headings_per_position=2)
    with quiet_stdout():
        a = detection_rates(config)
        b = detection_rates(config)
    assert a == b
    assert set(a["sensors"]) == {"scanner_0", "scanner_1", "scanner_2"}
    for name, v in a["sensors"].items():
        near = [x for x in v["bands"] if x["to_m"] <= 3.5 and x["placements"]]
        assert len(near) >= 3, name
        assert all(x["detected"] >= 0.9 * x["placements"] for x in near), (name, near)


def test_the_cli_prints_and_writes_the_detection_table(tmp_path, capsys):
    """`fenceless coverage --detection` writes detection_<safeguard>.json and prints a row per
    sensor; a bad --per-band is one line, exit 2."""
    args = ["coverage", "--detection", "--safeguard", "zones", "--per-band", "1"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    s = json.loads((tmp_path / "detection_zones.json").read_text())
    assert set(s["sensors"]) == {"scanner_0", "scanner_1", "scanner_2"}
    assert all(name in out for name in s["sensors"]) and "real cell" in out
    assert main(["coverage", "--detection", "--per-band", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fenceless: error:") and "per-band" in err[0]
