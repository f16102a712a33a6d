"""Shared fixtures: three-zone site folders written into tmp_path."""
import pytest

from mission_manager.mock import write_site


@pytest.fixture
def site_dir(tmp_path):
    return write_site(tmp_path)


@pytest.fixture
def unmapped_site_dir(tmp_path):
    return write_site(tmp_path, mapped=False)
