"""Fixtures of the package's tests: the exported FMUs and the `cosim` binary
that `cargo test -p e2e-tests --test python_package` (tests/tests/python_package.rs)
builds and names in COSIM_TEST_FMUS, COSIM_BIN and COSIM_WORKSPACE. Without
them the tests fail, saying how to run them: they never pass having run nothing."""

import os
import re
from pathlib import Path

import pytest


def _env(name: str) -> Path:
    v = os.environ.get(name)
    if not v:
        pytest.fail(f"{name} is not set: run these tests with `cargo test --release -p e2e-tests --test python_package`, which exports the FMUs and builds cosim")
    return Path(v)


@pytest.fixture(scope="session")
def fmus() -> Path:
    """The folder of the exported FMUs (test_faulty and the E6 units)."""
    return _env("COSIM_TEST_FMUS")


@pytest.fixture(scope="session")
def cosim_bin() -> Path:
    """The `cosim` binary (release build)."""
    return _env("COSIM_BIN")


@pytest.fixture(scope="session")
def workspace() -> Path:
    return _env("COSIM_WORKSPACE")


@pytest.fixture()
def e6(tmp_path, fmus, workspace) -> Path:
    """scenarios/e6_1800rpm_coupled.toml with its FMU and table paths pointing at the exported FMUs."""
    text = (workspace / "scenarios/e6_1800rpm_coupled.toml").read_text()
    text = text.replace('"../dist/', f'"{fmus}/').replace('"e6_dyno_load.csv"', f'"{workspace}/scenarios/e6_dyno_load.csv"')
    p = tmp_path / "e6_1800rpm_coupled.toml"
    p.write_text(text)
    return p


def faulty_scenario(folder: Path, fmus: Path, stop: float = 1.0, step: float = 0.01, parameters: str = "", name: str = "faulty.toml") -> Path:
    """One test_faulty unit `f` at a fixed step: y is the integral of 1 + u
    (u = 0 unless set), z = gain * u + offset (units/test_faulty)."""
    p = folder / name
    p.write_text(
        f"""[simulation]
stop_time = {stop!r}

[algorithm]
step = {step!r}

[[unit]]
name = "f"
fmu = "{fmus}/test_faulty.fmu"
[unit.parameters]
{parameters}
"""
    )
    return p


def line_of(text: str, pattern: str) -> int:
    """The 1-based line of the first line of `text` matching `pattern`."""
    for k, line in enumerate(text.splitlines(), 1):
        if re.search(pattern, line):
            return k
    raise AssertionError(f"{pattern!r} not in the text")
