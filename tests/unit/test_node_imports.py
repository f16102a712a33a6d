"""Every executable the product ships imports on this interpreter, with what it imports resolved.

`make test-py38` runs this file on Python 3.8 (ROS Noetic's, Ubuntu 20.04) with Debian's pure-Python rospy, actionlib
and rosbag on the path, so a node that would fail at import on a Noetic robot fails here. The executables under
src/*/nodes/ are a few lines that import an entry point: each one's imports are read with `ast` (running the script
would start the node) and imported, and every imported name must exist.
"""
import ast
import importlib
import os

import pytest

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _executables():
    out = []
    src = os.path.join(TOP, "src")
    for pkg in sorted(os.listdir(src)):
        nodes = os.path.join(src, pkg, "nodes")
        if os.path.isdir(nodes):
            out += [os.path.join(nodes, name) for name in sorted(os.listdir(nodes))
                    if os.path.isfile(os.path.join(nodes, name))]
    return out


EXECUTABLES = _executables()


def test_the_product_ships_executables():
    assert len(EXECUTABLES) >= 15, EXECUTABLES  # guards the discovery itself: an empty list would test nothing


@pytest.mark.parametrize("path", EXECUTABLES, ids=lambda p: os.path.relpath(p, os.path.join(TOP, "src")))
def test_node_executable_imports(path):
    with open(path, encoding="utf-8") as f:
        source = f.read()
    assert source.startswith("#!/usr/bin/env python3"), f"{path}: not a Python 3 script"
    tree = ast.parse(source, filename=path)  # also a syntax check on this interpreter
    imported = 0
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                importlib.import_module(alias.name)
                imported += 1
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            module = importlib.import_module(node.module)
            for alias in node.names:
                assert hasattr(module, alias.name), f"{path}: {node.module} has no {alias.name}"
            imported += 1
    assert imported, f"{path} imports nothing: what does it run?"

