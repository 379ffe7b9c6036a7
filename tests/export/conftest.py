import pytest

from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table


@pytest.fixture(scope="session")
def paper_table():
    """The default 25 x 16 table from the paper-shaped fits with a torque factor (a τ in
    every cell, no policy column; without the factor every cell holds the speed)."""
    return optimise_table(demo_fits(torque_factor=True), OptimiseConfig())


def require_tool(name: str) -> str:
    """Path of the program ``name``; fails in CI (which installs it), skips elsewhere."""
    import os
    import shutil

    path = shutil.which(name)
    if path is None:
        if os.environ.get("CI"):
            pytest.fail(f"{name} is not installed; .ci/run installs it")
        pytest.skip(f"{name} is not installed (CI installs it)")
    return path
