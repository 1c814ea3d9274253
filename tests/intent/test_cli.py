"""`mindeye train` and `mindeye eval intent` as a user runs them, on tiny datasets on disk."""

import json

import numpy as np
import pytest

from mindeye_kit.recording import write_recording


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, recording_factory):
    root = tmp_path_factory.mktemp("ds")
    for s in range(4):
        rec = recording_factory(s, seconds=25, subject=f"p{s % 2}")
        write_recording(rec, root / rec.recording_id)
    return root


def test_train_writes_a_checkpoint_that_the_plugin_loads(run, dataset, tmp_path):
    out = tmp_path / "net.pt"
    res = run(["train", str(dataset), "--model", "midas-net", "--out", str(out), "--epochs", "1",
               "--seed", "1", "--rank-weight", "1", "--rank-span", "0.5", "--label-span", "0.6",
               "--json"])
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["model"] == "midas-net" and summary["recordings"] == 4
    assert out.is_file() and out.stat().st_size < 2_000_000
    from mindeye_kit.plugins import PluginHost

    clf = PluginHost(load_entry_points=False).create("intent_classifier", "midas-net",
                                                     {"checkpoint": str(out)})
    assert clf.window == 30 and clf.feature_rate_hz == 30.0
    from mindeye_kit.intent.checkpoint import load_checkpoint

    config = load_checkpoint(out).trained_on["config"]  # how it was trained travels with it
    assert config["rank_weight"] == 1.0 and config["rank_span_s"] == 0.5
    assert config["label_span_s"] == 0.6


def test_eval_intent_json_has_the_issue_shape_and_a_report(run, dataset, tmp_path):
    res = run(["eval", "intent", str(dataset), "--protocol", "loso", "--models", "dwell,midas-net",
               "--epochs", "1", "--json", "--report", str(tmp_path / "rep")])
    assert res.returncode == 0, res.stderr
    result = json.loads(res.stdout)
    assert result["protocol"] == "loso"
    for name in ("dwell", "midas-net"):
        entry = result["models"][name]
        for key in ("accuracy", "balanced_accuracy", "f1", "target_top1"):
            assert set(entry[key]) == {"mean", "std"} and 0 <= entry[key]["mean"] <= 1
        assert len(entry["folds"]) == 2 and set(entry["per_subject"]) == {"p0", "p1"}
        assert entry["target_top1"]["mean"] <= result["reference"]["target_top1_ceiling"]["mean"]
        for row in entry["folds"]:  # the accuracy of always answering the larger class
            share = row["positives"] / row["windows"]
            assert row["majority_rate"] == pytest.approx(max(share, 1 - share))
    majority = [r["majority_rate"] for r in result["models"]["dwell"]["folds"]]
    assert result["reference"]["majority_rate"]["mean"] == pytest.approx(np.mean(majority))
    assert "Majority rate" in (tmp_path / "rep" / "report.md").read_text()
    for name in ("report.md", "accuracy_per_subject.png", "roc.png", "results.json"):
        assert (tmp_path / "rep" / name).stat().st_size > 100


def test_bad_datasets_get_one_line_errors(run, dataset, tmp_path, recording_factory):
    empty = tmp_path / "empty"
    empty.mkdir()
    res = run(["eval", "intent", str(empty)])
    assert res.returncode != 0 and "holds no recordings" in res.stderr
    assert "Traceback" not in res.stderr
    one = tmp_path / "one"
    rec = recording_factory(0, seconds=10, subject="only")
    write_recording(rec, one / "a")
    write_recording(recording_factory(1, seconds=10, subject="only"), one / "b")
    res = run(["eval", "intent", str(one), "--protocol", "loso", "--models", "dwell"])
    assert res.returncode != 0 and "at least 2 subjects" in res.stderr
    rec.intents = []
    write_recording(rec, tmp_path / "nolabels" / "a")
    res = run(["train", str(tmp_path / "nolabels"), "--out", str(tmp_path / "x.pt")])
    assert res.returncode != 0 and "no intent labels" in res.stderr
    assert "Traceback" not in res.stderr
    for flag, value, said in (("--window", "1", "--window must be at least 2"),
                              ("--candidates", "0", "--candidates must be at least 1")):
        res = run(["eval", "intent", str(dataset), flag, value])
        assert res.returncode == 2 and said in res.stderr and "Traceback" not in res.stderr


def test_a_missing_checkpoint_names_the_path_and_how_to_make_one(tmp_path):
    from mindeye_kit.errors import MindeyeError
    from mindeye_kit.plugins import PluginHost

    with pytest.raises(MindeyeError, match=r"no intent checkpoint at .*gone\.pt; make one with "
                                           r"`mindeye train"):
        PluginHost(load_entry_points=False).create("intent_classifier", "mindeye-net",
                                                   {"checkpoint": str(tmp_path / "gone.pt")})


def test_cli_feature_choices_are_the_feature_sets():
    # The CLI lists them without importing numpy (`mindeye --help` stays light): no drift.
    from mindeye_kit.commands._intent_options import FEATURE_SETS as cli_choices
    from mindeye_kit.gaze.features import FEATURE_SETS

    assert cli_choices == list(FEATURE_SETS)


def test_a_rank_span_without_a_rank_term_is_refused(run, dataset):
    res = run(["eval", "intent", str(dataset), "--models", "dwell", "--rank-span", "0.5"])
    assert res.returncode == 2
    assert "--rank-span 0.5 needs --rank-weight > 0" in res.stderr and "Traceback" not in res.stderr


def test_eval_intent_checks_model_names_before_reading_the_dataset(run, tmp_path):
    res = run(["eval", "intent", str(tmp_path / "not-read"), "--models", "dwell,nearestgaze"])
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "no intent classifier named 'nearestgaze'" in res.stderr and "installed:" in res.stderr


def test_eval_intent_evaluates_a_registered_classifier_beside_the_built_ins(
        mindeye_plugin, dataset, monkeypatch):
    """A third party's classifier is scored as it is, after fit() on each training part."""
    from click.testing import CliRunner

    from mindeye_kit import hookimpl
    from mindeye_kit.cli import _install_commands, cli

    fits = []

    class RatioMean:
        """Intent = the mean of the last channel (the gaze-on-object ratio)."""

        feature_rate_hz = 30.0
        window = 30

        def fit(self, windows, labels):
            fits.append((windows.shape, int(labels.sum())))

        def score(self, windows):
            return np.clip(windows[:, :, -1].mean(axis=1), 0.0, 1.0)

    class Plugin:
        @hookimpl
        def register_intent_classifiers(self, register):
            register("ratio-mean", RatioMean)

    mindeye_plugin(Plugin(), name="ratio-mean-plugin")
    monkeypatch.chdir(dataset.parent)
    _install_commands()
    res = CliRunner().invoke(cli, ["eval", "intent", str(dataset), "--protocol", "loso",
                                   "--models", "dwell,ratio-mean", "--epochs", "1", "--json"])
    assert res.exit_code == 0, res.output
    result = json.loads(res.stdout[res.stdout.index("{"):])
    assert set(result["models"]) == {"dwell", "ratio-mean"}
    assert len(result["models"]["ratio-mean"]["folds"]) == 2 and len(fits) == 2
    assert all(shape[1:] == (30, shape[2]) and shape[0] > 0 for shape, _ in fits)
    assert 0 <= result["models"]["ratio-mean"]["accuracy"]["mean"] <= 1


def test_train_gives_an_extra_dataset_only_its_share_and_refuses_a_share_without_one(
        run, dataset, tmp_path, recording_factory):
    extra = tmp_path / "synth"
    for s in range(10, 14):
        rec = recording_factory(s, seconds=25, subject=f"sim{s}")
        write_recording(rec, extra / rec.recording_id)
    out = tmp_path / "dwell.pt"
    res = run(["train", str(dataset), "--extra", str(extra), "--extra-share", "0.25",
               "--model", "dwell", "--max-windows", "200", "--out", str(out), "--json"])
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["recordings"] == 8
    from mindeye_kit.intent.checkpoint import load_checkpoint

    trained_on = load_checkpoint(out).trained_on
    assert trained_on["datasets"] == [str(dataset), str(extra)]
    assert trained_on["config"]["extra_share"] == 0.25
    assert trained_on["train_windows"] == 200 and trained_on["train_windows_extra"] == 50
    res = run(["train", str(dataset), "--extra-share", "0.25", "--out", str(out)])
    assert res.returncode == 2
    assert "--extra-share 0.25 needs an --extra dataset" in res.stderr
    assert "Traceback" not in res.stderr
