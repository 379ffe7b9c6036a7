"""One example per subcommand, shown at the end of its ``--help``.

The examples chain: ``doe`` writes the dataset that ``fit`` reads, whose fits
``optimise`` reads, whose table ``export`` and ``verify`` read.
"""

from __future__ import annotations

__all__ = ["EXAMPLES", "epilog"]

EXAMPLES = {
    "simulate": (
        "surrogate simulate --ho 0.3wr --vc 8 --cav 2.0 --plot trial.png --mdf trial.mf4",
        "one crossing of an obstacle of 30 % of the wheel radius at 8 m/s, damping "
        "2 N s/mm; prints the metrics, draws the trial and logs its time series as MDF4 "
        "(open it in CANape, INCA or asammdf)"),
    "doe": (
        "surrogate doe studies/designs/quick.toml --out data/quick.csv --jobs 2",
        "the quick study's 48 trials on two processes; rerun it to resume"),
    "fit": (
        "surrogate fit data/quick.csv --out fits.json --figures figures/",
        "response surfaces of every metric, with cross-validation and residual figures"),
    "validate": (
        "surrogate validate fits.json data/heldout.csv",
        "the fits' errors on trials they were not fitted on"),
    "optimise": (
        "surrogate optimise fits.json --out table.csv --vc 4:13:1 --ho-pct-wr 25,37.5,50",
        "the optimal damping (and torque, with torque data) at every vc x hO cell"),
    "export": (
        "surrogate export table.csv --format c --format dcm --out export/",
        "the table as C source and a DCM file for the controller"),
    "verify": (
        "surrogate verify table.csv --points 40 --fits fits.json --out verify.csv",
        "40 closed-loop trials with the table and with the baseline"),
    "run": (
        "surrogate run studies/quick.toml --jobs 2",
        "the quick study's whole chain into its run directory; a rerun redoes only what "
        "changed"),
    "refine": (
        "surrogate refine studies/refine_quick.toml --jobs 2",
        "the quick design's chain, then two rounds of 20 trials where the closed loop "
        "was wrong; rounds.csv holds the error per round"),
    "sensitivity": (
        "surrogate sensitivity studies/sensitivity.toml --dry-run",
        "what the sensitivity study would run, and its cost"),
    "calibrate": (
        "surrogate calibrate measured.csv --params mass_kg --out calibration.json",
        "the vehicle mass that best fits measured trials, with its standard error"),
}


def epilog(name: str) -> str | None:
    """The ``--help`` epilog of subcommand ``name``: its example and what it does.

    Examples
    --------
    >>> print(epilog("run"))
    example:
      surrogate run studies/quick.toml --jobs 2
        the quick study's whole chain into its run directory; a rerun redoes only
        what changed
    """
    if name not in EXAMPLES:
        return None
    import textwrap

    command, what = EXAMPLES[name]
    return f"example:\n  {command}\n" + textwrap.fill(what, 79, initial_indent="    ",
                                                       subsequent_indent="    ")
