"""Session fixtures of the pipeline tests: what several modules read is made once per pytest
run. A test that writes into one of these folders copies it first (the *_copy fixtures, or
shutil.copytree into its tmp_path): the shared files stay as made."""

import shutil

import pytest

from tests.pipeline.published import _publish, make_world
from tests.pipeline.runfiles import tiny_sweep


@pytest.fixture(scope="session")
def tiny_swept(tmp_path_factory):
    """tiny_sweep (WCSPH and i-LPSPH, experiment fig5_2d) once per run: (spec, results,
    the sweep's output). Read only."""
    return tiny_sweep(tmp_path_factory)


@pytest.fixture
def tiny_swept_copy(tiny_swept, tmp_path):
    """The session's tiny sweep with its results folder copied into this test's tmp_path,
    for a test that writes tables, figures, a report or foreign files into it."""
    spec, results, out = tiny_swept
    shutil.copytree(results, tmp_path / "res")
    return spec, tmp_path / "res", out


@pytest.fixture(scope="session")
def published_world(tmp_path_factory):
    """results/, specs/, records/ and a README copy (tests.pipeline.published.make_world),
    shared by the publish and compare tests."""
    return make_world(tmp_path_factory.mktemp("publish"))


@pytest.fixture(scope="session")
def published_page(published_world):
    """The page published from published_world (dated DATE, with the README's claims
    block). Read only."""
    out = published_world["base"] / "site"
    _publish(published_world, out)
    return out
