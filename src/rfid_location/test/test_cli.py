import csv
import json
import os

import pytest

from rfid_location.cli import build_parser, main


def _load(path):
    with open(path) as f:
        return json.load(f) if path.endswith(".json") else f.readlines()


SUBCOMMANDS = ("import-log", "import-csv", "cluster", "sweep", "train", "locate", "evaluate", "plot")


@pytest.mark.parametrize("cmd", SUBCOMMANDS)
def test_help(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    assert "usage: rfid-location" in capsys.readouterr().out


def test_every_subcommand_is_there():
    text = build_parser().format_help()
    assert all(c in text for c in SUBCOMMANDS)


def test_tiny_run_end_to_end(synthetic, tmp_path, capsys):
    bag, gtp, _gt = synthetic
    out = str(tmp_path / "out")
    common = ["--out-dir", out, "--quiet"]
    assert main(["cluster", bag, "--ground-truth", gtp, *common]) == 0
    summary = _load(os.path.join(out, "cluster.json"))
    assert set(summary["scores"]) == {"strict", "along", "3d"}
    assert summary["scores"]["3d"]["f1"] >= summary["scores"]["strict"]["f1"]
    assert main(["cluster", bag, "--ground-truth", gtp, "--max-blocks", "3", "--dendrogram", *common]) == 0
    assert os.path.getsize(os.path.join(out, "dendrogram.png")) > 1000
    assert main(["sweep", bag, "--ground-truth", gtp, "--coefficients", "SMC,BMC", "--bin-widths", "1,3",
                 "--methods", "average,ward.D2", *common]) == 0
    assert len(_load(os.path.join(out, "sweep.csv"))) == 1 + 2 * 2 * 2 * 3
    model = os.path.join(out, "model.npz")
    assert main(["train", bag, "--ground-truth", gtp, "--model", model, *common]) == 0
    assert main(["locate", bag, "--ground-truth", gtp, "--model", model, "--likelihood", "gaussian",
                 "--max-tags", "20", *common]) == 0
    est = _load(os.path.join(out, "estimates.json"))
    assert est["tags"] == 20 and est["error_map"]["n"] == 20
    assert main(["evaluate", bag, "--ground-truth", gtp, "--k-values", "5", "--d-max-values", "1.2",
                 "--max-tags", "8", *common]) == 0
    ev = _load(os.path.join(out, "evaluate.json"))
    assert len(ev["results"]) == 2 and os.path.exists(os.path.join(out, "errors_uniform.png"))
    assert ev["auto"]["choice"]["chosen"]["k_min"] == 5 and ev["auto"]["choice"]["chosen"]["d_max_m"] == 1.2
    assert main(["locate", bag, "--ground-truth", gtp, "--model", model, "--phase", "--max-tags", "10",
                 *common]) == 0
    est = _load(os.path.join(out, "estimates.json"))
    assert est["phase"] and est["phase_fit"]["kappa"] > 0
    with open(os.path.join(out, "estimates.csv"), newline="") as f:
        assert all(int(r["phase_pairs"]) > 0 for r in csv.DictReader(f))
    # (auto's choice ran in the first evaluate, which test_references checks; here only the grid)
    assert main(["evaluate", bag, "--ground-truth", gtp, "--k-values", "5", "--d-max-values", "1.2",
                 "--likelihoods", "uniform", "--phase", "--negative", "--max-tags", "6", "--no-auto", *common]) == 0
    ev = _load(os.path.join(out, "evaluate.json"))
    assert [(r["negative"], r["phase"]) for r in ev["results"]] == [(False, False), (True, False), (False, True),
                                                                     (True, True)]
    assert ev["auto"] is None
    assert os.path.exists(os.path.join(out, "errors_uniform_neg_phase.png"))
    assert main(["plot", "model", "--model", model, "--k-values", "5", "--d-max-values", "1.2",
                 "--antenna", "antenna_1_1", *common]) == 0
    assert main(["plot", "streams", bag, "--ground-truth", gtp, "--max-blocks", "2", *common]) == 0
    assert main(["plot", "errors", bag, "--ground-truth", gtp, "--estimates", os.path.join(out, "estimates.csv"),
                 *common]) == 0
    leftovers = [f for f in os.listdir(out) if ".tmp-" in f or ".part" in f]
    assert leftovers == []


def test_bad_input_exits_2_with_a_message(tmp_path, capsys):
    assert main(["train", str(tmp_path / "none.bag"), "--ground-truth", "x.csv", "--model", "m.npz",
                 "--quiet"]) == 2
    assert "does not exist" in capsys.readouterr().err
