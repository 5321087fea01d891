"""vservo: vision-based robot control (image-based visual servoing), from Python.

The C++ library bound with pybind11 (the extension module ``vservo._vservo``) plus a few helpers
written in Python. Everything is SI (m, rad, s) unless a name says otherwise (``_px``, ``_deg``,
``_mm``). Poses are 4x4 homogeneous matrices ``aMb`` (``p_a = aMb @ p_b``); twists are
``(v, w)``, linear part first, in the frame their name says (``cV``: the camera's twist in the
camera frame). Inputs are numpy float64 arrays (or lists of numbers) of the documented shape: any
other dtype or shape is refused with a ``TypeError``/``ValueError`` naming the argument. Setup
errors of the library are ``ValueError`` with the library's message; control steps return a
``StepStatus``, never raise. See docs/python.md.

    import vservo
    result = vservo.run("scenarios/ibvs_4pts.yaml")
    result.summary["status"], result.trajectory["t"]
"""

from __future__ import annotations

import json as _json
import os as _os
import time as _time
from pathlib import Path as _Path

import numpy as _np

from ._vservo import *  # noqa: F401,F403
from ._vservo import __version__  # noqa: F401
from . import _vservo

__all__ = [n for n in dir(_vservo) if not n.startswith("_")] + [
    "run", "scenario", "sweep", "RunResult", "SweepResult", "trajectory_array", "frames",
]


def scenario(source, name: str | None = None) -> "_vservo.Scenario":
    """A validated Scenario from a file path (str or Path), a dict (the file's content as Python
    data, e.g. ``yaml.safe_load`` of a scenario file) or a Scenario (returned as is).

    A dict is given to the library's parser as JSON (a subset of YAML), so it is checked exactly
    like a file; ``name`` (default ``"<dict>"``) names it in error messages and is the default
    scenario name. Raises ``vservo.ScenarioError`` (a ValueError) "file:line:column: field: reason".
    """
    if isinstance(source, _vservo.Scenario):
        return source
    if isinstance(source, dict):
        text = _json.dumps(source, allow_nan=False)
        return _vservo.parse_scenario(text, name or "<dict>")
    if isinstance(source, (str, _os.PathLike)):
        return _vservo.load_scenario(_os.fspath(source))
    raise TypeError(f"scenario: expected a path, a dict or a Scenario, got {type(source).__name__}")


def frames(source, skip_failed: bool = True, poll_s: float = 0.001):
    """The New frames of an image source (ImageFileSource, VideoFileSource, LiveCameraSource,
    ThreadedCamera, or the result of open_image_source), in order, until it ends: each a Frame
    with ``.image`` (uint8 numpy array), ``.index`` (the source's number of the frame: not a count
    of the delivered frames, see Frame.index) and ``.capture_time_s``.

    A Failed frame (a missing, unreadable or wrong-size file, a frame the decoder could not
    return) is skipped when ``skip_failed`` (``source.last_error`` says why), else raises
    ``RuntimeError`` with that reason. A source with nothing new yet (``FrameStatus.NoFrame``: a
    ThreadedCamera between two captures) is polled again after sleeping ``poll_s`` seconds (not a
    busy wait; a ThreadedCamera never ends: break out of the loop).

        for k, f in enumerate(vservo.frames(vservo.ImageFileSource("seq/image.%04d.pgm"))):
            ok = tracker.initialise(f.image, seed) if k == 0 else tracker.track(f.image)
    """
    while True:
        status, frame = source.grab_next()
        if status == _vservo.FrameStatus.New:
            yield frame
        elif status == _vservo.FrameStatus.Ended:
            return
        elif status == _vservo.FrameStatus.Failed:
            if not skip_failed:
                raise RuntimeError(f"{source.name()}: frame failed: {source.last_error}")
        else:
            _time.sleep(poll_s)


def trajectory_array(columns, data, text_column, text):
    """A numpy structured array with one float64 field per column and the text column last."""
    width = max([len(t) for t in text] + [1])
    dtype = [(c, "f8") for c in columns] + [(text_column, f"U{width}")]
    arr = _np.empty(len(text), dtype=dtype)
    for i, c in enumerate(columns):
        arr[c] = data[:, i]
    arr[text_column] = text
    return arr


class RunResult:
    """A scenario run: ``summary`` (dict, exactly summary.json's content), ``summary_json`` (the
    text, byte for byte as ``vservo run`` writes it), ``trajectory`` (numpy structured array, the
    columns of trajectory.csv at full precision), ``status`` (RunStatus), ``converged``."""

    def __init__(self, native):
        self._native = native
        self._summary = None
        self._trajectory = None

    @property
    def status(self):
        return self._native.status

    @property
    def converged(self) -> bool:
        return self._native.converged

    @property
    def scenario(self):
        return self._native.scenario

    @property
    def summary_json(self) -> str:
        return self._native.summary_json()

    @property
    def summary(self) -> dict:
        if self._summary is None:
            self._summary = _json.loads(self._native.summary_json())
        return self._summary

    @property
    def trajectory(self):
        if self._trajectory is None:
            self._trajectory = trajectory_array(
                self._native.trajectory_columns(), self._native.trajectory_data(),
                self._native.trajectory_text_column(), self._native.trajectory_text())
        return self._trajectory

    def to_dataframe(self):
        """The trajectory as a pandas DataFrame (ImportError when pandas is not installed:
        Debian's python3-pandas)."""
        import pandas  # noqa: PLC0415
        return pandas.DataFrame(self.trajectory)

    def write(self, out) -> None:
        """Writes trajectory.csv then summary.json into ``out`` (each atomically)."""
        self._native.write(_os.fspath(out))

    def __repr__(self):
        return f"RunResult({self.scenario.name!r}, status={self.status.text})"


def run(source, out=None) -> RunResult:
    """Runs a scenario (a path, a dict or a Scenario; see ``scenario()``) and returns its
    RunResult. With ``out`` (a folder), writes trajectory.csv and summary.json as
    ``vservo run --out`` does. The run releases the GIL. Ctrl-C ends it at its next cycle with
    status interrupted (the files are written with ``out``) and raises ``vservo.Interrupted``, a
    KeyboardInterrupt whose ``.result`` is the RunResult. ValueError if the task does not validate.
    """
    sc = scenario(source)
    try:
        native = _vservo.run_scenario(sc, None if out is None else _os.fspath(out))
    except _vservo.Interrupted as e:
        e.result = RunResult(e.result)
        raise
    return RunResult(native)


class SweepResult:
    """A sweep's runs: ``records`` (one dict per run: index, seed, perturbation, status,
    converged, metrics, note, wall_s), ``runs_csv`` (runs.csv's text), ``aggregate`` (dict,
    aggregate.json's content), ``hash`` (the spec's hash)."""

    def __init__(self, raw: dict):
        self.records = raw["records"]
        self.hash = raw["hash"]
        self.threads = raw["threads"]
        self.wall_s = raw["wall_s"]
        self.interrupted = raw.get("interrupted", False)
        self.runs_csv = raw.get("runs_csv")
        self.aggregate = _json.loads(raw["aggregate"]) if raw.get("aggregate") else None

    def success_rate(self) -> float:
        valid = [r for r in self.records if r["status"] not in ("invalid", "error", "")]
        return sum(r["converged"] for r in valid) / len(valid) if valid else float("nan")

    def to_dataframe(self):
        """The records as a pandas DataFrame, perturbations and metrics as columns."""
        import pandas  # noqa: PLC0415
        rows = []
        for r in self.records:
            row = {k: v for k, v in r.items() if k not in ("perturbation", "metrics")}
            row.update(r["perturbation"])
            row.update(r["metrics"])
            rows.append(row)
        return pandas.DataFrame(rows)


def sweep(source, runs: int = 20, seed: int = 1, params: dict | None = None, grid: dict | None = None,
          threads: int = 0, shard: str = "1/1", progress=None, out=None) -> SweepResult:
    """A robustness sweep (docs/robustness.md): the scenario file ``source`` run ``runs`` times
    per grid point with seeded perturbations. ``params``: fixed values ({"pixel_noise_px": 0.5});
    ``grid``: {key: [values]} varied together (all lists the same length); ``threads``: 0 = all
    cores; ``progress(done, total, elapsed_s)`` is called about every 0.25 s. With ``out``,
    writes sweep.json, runs.csv and aggregate.json as ``vservo sweep --out``. Ctrl-C stops
    handing out runs and raises vservo.Interrupted (nothing written, as the command line).
    ``vservo.sweep_parameters()`` lists the keys."""
    if isinstance(source, dict):
        text, file_name = _json.dumps(source, allow_nan=False), "<dict>"
    else:
        path = _Path(_os.fspath(source))
        text, file_name = path.read_text(), path.name
    grid_list = [(k, [float(x) for x in v]) for k, v in (grid or {}).items()]
    try:
        raw = _vservo.run_sweep(text, file_name, int(runs), int(seed), {k: float(v) for k, v in (params or {}).items()},
                                grid_list, int(threads), shard, progress, None if out is None else _os.fspath(out))
    except _vservo.Interrupted as e:
        e.result = SweepResult(e.result)
        raise
    return SweepResult(raw)
