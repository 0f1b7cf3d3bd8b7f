"""``fenceless report DIR``: rebuild ``DIR/report.md`` and its figures from the saved results."""

from __future__ import annotations

from pathlib import Path

import click

from fenceless.experiments.cli.options import prepare_out_dir


@click.command("report")
@click.argument("out_dir", type=click.Path(file_okay=False, path_type=Path))
def report_command(out_dir: Path) -> None:
    """Rebuild OUT_DIR/report.md and its figures from OUT_DIR/results.parquet."""
    from fenceless.experiments.batch.results import load_results
    from fenceless.experiments.report.faults import fault_free
    from fenceless.experiments.report.markdown import write_report
    from fenceless.experiments.report.tables import overall_table

    if out_dir.is_dir():  # a missing folder: load_results names the missing results file
        prepare_out_dir(out_dir, "OUT_DIR")
    table = load_results(out_dir)
    path = write_report(out_dir, table)
    clean = fault_free(table)
    click.echo(overall_table(clean) if not clean.empty else "no fault-free episode")
    click.echo(f"report: {path}")
