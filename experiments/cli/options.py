"""What the commands share: option types (:class:`SafeguardChoice`, :class:`FiniteFloat`), the
common options (:func:`scenario_option`, :func:`cell_option`, :func:`seed_option`,
:func:`duration_option`,
:func:`workers_option`, :func:`scheduler_option`) and the ``--out`` checks every command makes
before any work (:func:`prepare_out_dir`, :func:`prepare_out_file`)."""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from fenceless.safety.errors import SafetyError
from fenceless.safety.registry import POLICY_PREFIX, safeguard_class, safeguard_names

F = TypeVar("F", bound=Callable[..., Any])


class SafeguardChoice(click.Choice):
    """The registered safeguards, read when the command line is parsed (so a safeguard
    registered after import, e.g. by a plugin or a test, is a valid choice), or a policy
    ``policy:package.module:name`` (:mod:`fenceless.safety.policy`), imported to check it."""

    name = "safeguard"

    def __init__(self) -> None:
        super().__init__(safeguard_names())

    def convert(
        self, value: object, param: click.Parameter | None, ctx: click.Context | None
    ) -> str:
        if isinstance(value, str) and value.startswith(POLICY_PREFIX):
            try:
                safeguard_class(value)
            except SafetyError as exc:
                self.fail(str(exc), param, ctx)
            return value
        return str(super().convert(value, param, ctx))

    @property  # type: ignore[override]
    def choices(self) -> list[str]:
        return safeguard_names()

    @choices.setter
    def choices(self, value: object) -> None:  # set once by click.Choice.__init__
        pass


class FiniteFloat(click.ParamType):
    """A finite number > 0 (``nan``, ``inf`` and numbers <= 0 are refused)."""

    name = "number"

    def __init__(self, unit: str) -> None:
        self.unit = unit

    def convert(
        self, value: object, param: click.Parameter | None, ctx: click.Context | None
    ) -> float:
        expected = f"expected a number > 0 [{self.unit}]"
        if isinstance(value, float):
            v = value
        else:
            try:
                v = float(str(value).strip())
            except ValueError:
                self.fail(f"{value!r} is not a number; {expected}", param, ctx)
        if not math.isfinite(v):
            self.fail(f"{value!r} is not a finite number; {expected}", param, ctx)
        if not v > 0.0:
            self.fail(f"{value!r}, {expected}", param, ctx)
        return v


def scenario_option(
    help_text: str = "Built-in scenario name or a scenario .toml file.",
) -> Callable[[F], F]:
    """``--scenario NAME|FILE`` (default ``default``)."""
    return click.option("--scenario", default="default", show_default=True, help=help_text)


def cell_option(
    help_text: str = "Built-in cell name (scara, kr6) or a cell .toml file (default: the "
    "scenario's cell, else scara).",
) -> Callable[[F], F]:
    """``--cell NAME|FILE`` (default None: the scenario's own cell, else ``scara``)."""
    return click.option("--cell", default=None, metavar="NAME|FILE", help=help_text)


def seed_option(
    default: int = 1, help_text: str = "Seed of every random draw (an integer >= 0)."
) -> Callable[[F], F]:
    """``--seed N`` (an integer >= 0)."""
    return click.option(
        "--seed", type=click.IntRange(min=0), default=default, show_default=True, help=help_text
    )


def duration_option(
    help_text: str = "Episode length [s] (default: the scenario's; at most an hour).",
    default: float | None = None,
) -> Callable[[F], F]:
    """``--duration S`` (a finite number > 0 [s])."""
    return click.option(
        "--duration",
        type=FiniteFloat("s"),
        default=default,
        show_default=default is not None,
        help=help_text,
    )


def workers_option() -> Callable[[F], F]:
    """``--workers N`` local processes (default: the number of cores)."""
    return click.option(
        "--workers",
        type=click.IntRange(min=1),
        default=None,
        help="Local worker processes (default: the number of cores).",
    )


def scheduler_address(ctx: click.Context, param: click.Parameter, value: str | None) -> str | None:
    """The ``--scheduler`` callback: the address, its form checked (a click.BadParameter)."""
    from fenceless.experiments.batch.dask_address import check_scheduler_address
    from fenceless.experiments.errors import ScenarioError

    if value is None:
        return None
    try:
        return check_scheduler_address(value)
    except ScenarioError as exc:
        raise click.BadParameter(str(exc).removeprefix(f"--scheduler {value!r}: ")) from None


def scheduler_option() -> Callable[[F], F]:
    """``--scheduler ADDRESS`` of a Dask distributed cluster (its form checked when parsed)."""
    return click.option(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        callback=scheduler_address,
        help="Run on a Dask distributed cluster (e.g. tcp://host:8786); needs fenceless[dask].",
    )


def prepare_out_dir(out_dir: Path, option: str = "--out") -> list[Path]:
    """Create ``out_dir`` (and its missing parents) and check a file can be written there,
    before any work; returns the folders it created (deepest last).

    Raises:
        click.BadParameter: the folder cannot be created or written to (naming it and why).
    """
    if out_dir.exists() and not out_dir.is_dir():
        raise click.BadParameter(
            f"{str(out_dir)!r} is a file; expected a folder", param_hint=f"'{option}'"
        )
    missing: list[Path] = []
    try:
        missing = [p for p in (out_dir, *out_dir.parents) if not p.exists()]
        out_dir.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out_dir):
            pass
    except OSError as exc:
        remove_empty(list(reversed(missing)))
        reason = exc.strerror or str(exc)
        raise click.BadParameter(
            f"cannot write in {str(out_dir)!r}: {reason}; expected a writable folder",
            param_hint=f"'{option}'",
        ) from None
    return list(reversed(missing))


def remove_empty(folders: list[Path]) -> None:
    """Remove the folders this run created, deepest first, if they are still empty."""
    for p in reversed(folders):
        try:
            p.rmdir()
        except OSError:
            return


def prepare_out_file(path: Path, option: str = "--out") -> list[Path]:
    """Check that the file ``path`` can be written (its folder created if missing, a file
    written there) before any work; returns the folders created.

    Raises:
        click.BadParameter: ``path`` is a folder, or its folder cannot be written.
    """
    if path.is_dir():
        raise click.BadParameter(
            f"{str(path)!r} is a folder; expected a file path", param_hint=f"'{option}'"
        )
    return prepare_out_dir(path.parent if str(path.parent) else Path("."), option)
