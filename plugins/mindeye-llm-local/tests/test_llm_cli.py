"""`mindeye llm infer/plan` with the real local model, run as the installed command."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

MINDEYE = Path(sys.executable).with_name("mindeye")


def run(*args, cwd):
    return subprocess.run([str(MINDEYE), *args], capture_output=True, text=True, timeout=240,
                          cwd=cwd)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory, smollm2):  # smollm2: makes sure the cache is built
    folder = tmp_path_factory.mktemp("cli")
    (folder / "mindeye.toml").write_text("[plugins.smollm2]\nthreads = 1\n")
    return folder


def test_batch_infer_writes_one_json_line_per_input(workdir):
    batch = workdir / "in.jsonl"
    batch.write_text('{"objects": ["kettle", "cup"]}\n\n{"objects": ["watering can", "plant"]}\n')
    done = run("llm", "infer", "--batch", str(batch), "--json", cwd=workdir)
    assert done.returncode == 0, done.stderr
    rows = [json.loads(line) for line in done.stdout.splitlines()]
    assert [r["objects"] for r in rows] == [["kettle", "cup"], ["watering can", "plant"]]
    assert all(1 <= len(r["intentions"]) <= 3 and r["latency_s"] > 0 for r in rows)
    assert rows[1]["intentions"][0]["objects"]


def test_plan_prints_validated_steps(workdir):
    done = run("llm", "plan", "--intention", "water the plant", "--objects",
               "watering can,plant", "--json", cwd=workdir)
    assert done.returncode == 0, done.stderr
    steps = json.loads(done.stdout)["steps"]
    assert {"skill": "water", "args": {"plant": "plant"}} in steps


def test_bad_batch_line_names_file_and_line(workdir):
    batch = workdir / "bad.jsonl"
    batch.write_text('{"objects": ["cup"]}\n{"objects": "cup"}\n')
    done = run("llm", "infer", "--batch", str(batch), "--json", cwd=workdir)
    assert done.returncode == 1  # line 1 is answered, line 2 is reported
    assert json.loads(done.stdout.splitlines()[0])["intentions"]
    assert f"{batch}:2" in done.stderr and "Traceback" not in done.stderr


def test_explain_shows_roles_their_source_and_why(workdir):
    (workdir / "lab_objects.toml").write_text(
        '[lists]\nmedicine = ["zorbel drops"]\n')
    (workdir / "lab.toml").write_text('[plugins.smollm2]\nthreads = 1\n'
                                      '[reasoning]\nknowledge = ["lab_objects.toml"]\n')
    done = run("llm", "explain", "--config", "lab.toml", "--objects",
               "zorbel drops,glass of water", "--json", cwd=workdir)
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    drops, glass = doc["roles"]
    assert drops["source"] == "knowledge" and "lab_objects.toml" in drops["why"]
    assert "medicine" in drops["roles"]
    assert glass["source"] == "composition" and "drink" in glass["roles"]
    assert doc["candidates"][0]["why"].startswith("combination")
    assert doc["candidates"][0]["standing"] == "knowledge"  # no label here is left to a guess
    assert any(c["text"].startswith("take the") for c in doc["candidates"] if c["asked"])
