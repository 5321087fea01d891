"""Shared fixtures of the vservo Python tests (run by CTest: python_pytest, PYTHONPATH=build/python)."""
import os
import pathlib

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("VSERVO_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture
def source_dir():
    return SOURCE_DIR


@pytest.fixture
def scenarios():
    return SOURCE_DIR / "scenarios"


@pytest.fixture
def cli():
    path = os.environ.get("VSERVO_CLI")
    if not path:
        pytest.fail("VSERVO_CLI is not set (run the tests through CTest)")
    return path
