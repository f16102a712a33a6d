"""`cluster` does not import the plotting code (matplotlib: about half a second) that it does not use (issue 19)."""
import subprocess
import sys

CHECK = """
import sys
from rfid_location.cli import main
rc = main(sys.argv[1:])
heavy = sorted(m for m in ("matplotlib", "matplotlib.pyplot", "rfid_location.plots")
               if m in sys.modules)
print("loaded:", ",".join(heavy))
sys.exit(rc)
"""


def _loaded(argv):
    r = subprocess.run([sys.executable, "-c", CHECK, *argv], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip().splitlines()[-1]


def test_cluster_imports_no_plotting(synthetic, tmp_path):
    bag, gtp, _ = synthetic
    out = ["--quiet", "--out-dir", str(tmp_path)]
    assert _loaded(["cluster", bag, "--ground-truth", gtp, "--bin-width", "1", *out]) == "loaded:"
    # the figures still come when asked for
    assert _loaded(["cluster", bag, "--ground-truth", gtp, "--bin-width", "1", "--dendrogram", *out]) == \
        "loaded: matplotlib,matplotlib.pyplot,rfid_location.plots"
