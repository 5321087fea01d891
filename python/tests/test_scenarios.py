"""Scenario runs from Python: the same summary as the command line, bit for bit; the trajectory as a
structured array; a dict scenario; sweeps with a progress callback against `vservo sweep`."""
import csv
import json
import subprocess

import numpy as np
import pytest
import yaml

import vservo


def cli_run(cli, scenario, out):
    r = subprocess.run([cli, "run", str(scenario), "--out", str(out), "--quiet"], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    return r.returncode


@pytest.mark.parametrize("name", ["ibvs_4pts", "i4r_paper_one_rod"])
def test_a_scenario_run_from_python_gives_the_command_lines_files_byte_for_byte(cli, scenarios, tmp_path, name):
    path = scenarios / f"{name}.yaml"
    rc = cli_run(cli, path, tmp_path / "cli")
    res = vservo.run(str(path), out=tmp_path / "py")
    assert res.converged == (rc == 0)
    cli_summary = (tmp_path / "cli" / "summary.json").read_text()
    assert res.summary_json == cli_summary
    assert (tmp_path / "py" / "summary.json").read_text() == cli_summary
    assert (tmp_path / "py" / "trajectory.csv").read_bytes() == (tmp_path / "cli" / "trajectory.csv").read_bytes()
    assert res.summary == json.loads(cli_summary)
    assert res.summary["status"] == res.status.text


def test_the_trajectory_is_a_structured_array_matching_trajectory_csv(cli, scenarios, tmp_path):
    path = scenarios / "ibvs_4pts.yaml"
    cli_run(cli, path, tmp_path)
    res = vservo.run(path)
    traj = res.trajectory
    with open(tmp_path / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert list(traj.dtype.names) == header
    assert len(traj) == len(body) > 10
    for j, col in enumerate(header[:-1]):
        ref = np.array([float(r[j]) for r in body])
        np.testing.assert_allclose(traj[col], ref, rtol=1e-11, atol=1e-300, equal_nan=True)
    assert list(traj[header[-1]]) == [r[-1] for r in body]
    assert traj.dtype[header[0]] == np.float64


def test_a_dict_scenario_runs_like_its_file(scenarios):
    path = scenarios / "ibvs_4pts.yaml"
    data = yaml.safe_load(path.read_text())
    from_file = vservo.run(path)
    from_dict = vservo.run(data)
    a, b = from_file.summary, from_dict.summary
    assert b["scenario_file"] == "<dict>"
    a.pop("scenario_file"), b.pop("scenario_file")
    assert a == b
    data["stop"]["max_iterations"] = 5
    short = vservo.run(data)
    assert short.status == vservo.RunStatus.MaxIterations and short.summary["iterations"] == 5


def test_a_sweep_reports_progress_and_writes_the_command_lines_runs_csv(cli, scenarios, tmp_path):
    path = scenarios / "ibvs_4pts.yaml"
    calls = []
    res = vservo.sweep(path, runs=4, seed=7, params={"pixel_noise_px": 0.5}, grid={"start_deg": [1.0, 3.0]},
                       threads=2, progress=lambda done, total, t: calls.append((done, total)), out=tmp_path / "py")
    assert calls and calls[-1] == (8, 8)
    assert len(res.records) == 8 and res.aggregate is not None
    assert all(r["status"] for r in res.records)
    r = subprocess.run([cli, "sweep", str(path), "--runs", "4", "--seed", "7", "--pixel-noise-px", "0.5",
                        "--grid", "start_deg=1,3", "--threads", "1", "--out", str(tmp_path / "cli"), "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    def without_wall(text):
        return [line.rsplit(",", 1)[0] for line in text.splitlines()]
    cli_csv = (tmp_path / "cli" / "runs.csv").read_text()
    assert without_wall(res.runs_csv) == without_wall(cli_csv)
    assert without_wall((tmp_path / "py" / "runs.csv").read_text()) == without_wall(cli_csv)
    assert json.loads((tmp_path / "py" / "aggregate.json").read_text()) == res.aggregate
    assert json.loads((tmp_path / "cli" / "aggregate.json").read_text()) == res.aggregate


def test_the_trajectory_and_sweep_records_as_pandas_dataframes(scenarios):
    import pandas  # Debian's python3-pandas (scripts/install-deps.sh)
    res = vservo.run(scenarios / "ibvs_4pts.yaml")
    df = res.to_dataframe()
    assert isinstance(df, pandas.DataFrame)
    assert list(df.columns) == list(res.trajectory.dtype.names) and len(df) == len(res.trajectory)
    np.testing.assert_array_equal(df["feature_error"].to_numpy(), res.trajectory["feature_error"])
    sw = vservo.sweep(scenarios / "ibvs_4pts.yaml", runs=2, params={"pixel_noise_px": 0.2}, threads=1)
    sdf = sw.to_dataframe()
    assert len(sdf) == 2 and "final_feature_error" in sdf.columns and "status" in sdf.columns
