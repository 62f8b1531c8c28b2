"""``eegctl sample-data``: write the bundled synthetic recording (EDF + CHB-MIT summary)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from eegctl.cli.common import int_max, int_min, ranged
from eegctl.io.paths import check_out_folder
from eegctl.options import SAMPLE_SEED

DEFAULT_OUT = Path("data")


def register(app: typer.Typer) -> None:
    """Add the ``sample-data`` command to ``app``."""

    @app.command("sample-data")
    def sample_data(
        out: Annotated[
            Path, typer.Option("--out", help="Output folder (created if missing).")
        ] = DEFAULT_OUT,
        seed: Annotated[int, typer.Option("--seed", min=int_min("seed"), max=int_max("seed"), help=ranged("Seed of the generator.", "seed"))] = (
            SAMPLE_SEED
        ),
        duration: Annotated[
            int,
            typer.Option(
                "--duration", min=20, help="Length in whole seconds (seizure at 5/12..3/4 of it)."
            ),
        ] = 240,
    ) -> None:
        """Write a synthetic 23-channel, 256 Hz CHB-MIT-style recording with one seizure.

        Writes OUT/chb00_01.edf and OUT/chb00-summary.txt (deterministic from --seed).

        Example: eegctl sample-data --out data/
        """
        check_out_folder(out)
        from eegctl.io.sample import write_sample_recording

        paths = write_sample_recording(out, seed=seed, duration_s=duration)
        typer.echo(f"wrote {paths['edf']}")
        typer.echo(f"wrote {paths['summary']}")
