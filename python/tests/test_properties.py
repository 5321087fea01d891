"""Property-based tests (python3-hypothesis) of every public function of vservo that takes arrays
or indices (hostile_worker.TARGETS): random shapes (empty ones included), dtypes, layouts
(strided views, transposes, Fortran order, read-only, lists, 0-d), values (NaN, +-Inf, huge,
negative, zero), huge and negative indices, wrong-size images. Each call must return or raise
TypeError, ValueError or IndexError (vservo's documented errors) - never crash, hang, or raise
anything else.

Each case runs in a worker process (hostile_worker.py) under a timeout: a segfault or an abort is
a dead worker, a hang a silent one; either fails the test with the case (shrunk by hypothesis)
instead of killing pytest. CTest: python_properties (label python), about 30-60 s; the number of
examples per target is VSERVO_HYPOTHESIS_EXAMPLES (default 15)."""
import os
import pathlib
import selectors
import subprocess
import sys
import tempfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

WORKER = pathlib.Path(__file__).with_name("hostile_worker.py")
TIMEOUT_S = 30.0  # per case: a legitimate call takes milliseconds; generous for a loaded CI machine
EXAMPLES = int(os.environ.get("VSERVO_HYPOTHESIS_EXAMPLES", "15"))
ALLOWED = {"TypeError", "ValueError", "IndexError", "ScenarioError"}

sys.path.insert(0, str(WORKER.parent))
import hostile_worker  # noqa: E402  (the target table; its module-level objects are cheap)


class Worker:
    """One worker process, restarted after a crash or a hang."""

    def __init__(self):
        self.proc = None
        self.err = None

    def start(self):
        self.err = tempfile.TemporaryFile()  # not a pipe: a chatty worker must not block on it
        self.proc = subprocess.Popen([sys.executable, "-X", "faulthandler", str(WORKER)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.err, env=dict(os.environ))
        ready = self.receive(60.0)
        assert ready is not None and ready[0] == "ready", ready

    def receive(self, timeout):
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        if not sel.select(timeout):
            return None
        return hostile_worker.read_message(self.proc.stdout)

    def call(self, target, descriptions):
        if self.proc is None or self.proc.poll() is not None:
            self.start()
        try:
            hostile_worker.write_message(self.proc.stdin, (target, descriptions))
        except BrokenPipeError:
            return self.died("died before the call")
        answer = self.receive(TIMEOUT_S)
        if answer is None:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
                self.proc = None
                return ("hung", f"no answer within {TIMEOUT_S} s")
            return self.died("died")
        return answer

    def died(self, what):
        self.proc.wait()
        self.err.seek(0)
        err = self.err.read().decode(errors="replace")[-3000:]
        rc = self.proc.returncode
        self.proc = None
        return ("crashed", f"worker {what} (exit status {rc}):\n{err}")

    def close(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.close()


# ---- hostile arguments (descriptions; the worker builds them) ----
SPECIAL = [0.0, 1.0, -1.0, 0.5, 1e-300, -2.5, 1e308, -1e308, float("nan"), float("inf"), float("-inf"), 100.0, 3.0]
values = st.lists(st.sampled_from(SPECIAL) | st.floats(-1e3, 1e3), min_size=1, max_size=6)
dims = st.sampled_from([0, 1, 2, 3, 4, 6, 8, 16]) | st.integers(0, 20)
shapes = st.lists(dims, min_size=0, max_size=3).map(tuple) | st.sampled_from(
    [(3,), (6,), (2, 4), (3, 4), (4, 4), (3, 3), (2, 1), (16, 3), (3, 16), (2, 0), (0, 3), (4, 2), (6, 6), (8,), (0,)])
dtypes = st.sampled_from(["float64"] * 6 + ["float32", "int64", "int32", "uint8", "bool", "complex128", "object"])
layouts = st.sampled_from(["C"] * 4 + ["fortran", "strided", "transposed", "readonly", "list", "0d"])
arrays = st.tuples(st.just("array"), dtypes, shapes, values, layouts)

image_shapes = st.sampled_from([(160, 200), (48, 64), (160, 200, 3), (160, 200, 4), (200, 160), (0, 200), (1, 1),
                                (3, 160, 200), (2, 48, 64), (160,), ()]) | st.tuples(st.integers(0, 70), st.integers(0, 70))
images = st.tuples(st.just("array"), st.sampled_from(["uint8"] * 5 + ["float64", "int64", "bool"]), image_shapes,
                   st.lists(st.integers(0, 255).map(float), min_size=1, max_size=8),
                   st.sampled_from(["C"] * 4 + ["fortran", "strided", "transposed", "readonly", "list"]))

indices = st.sampled_from([0, 1, 3, 15, 16, -1, -16, 10**6, -10**6, 2**31, 2**63, 2**70, -2**70, True])
scalars = st.sampled_from(SPECIAL) | st.floats(allow_nan=True, allow_infinity=True)
others = st.sampled_from([None, "text", b"bytes", [], [[1.0, 2.0], [3.0]], {"a": 1}, (1.0, "x")])
hostile = st.one_of(arrays, arrays, arrays, images, indices.map(lambda i: ("value", i)),
                    scalars.map(lambda x: ("value", x)), others.map(lambda o: ("value", o)))


def check(worker, target, descriptions):
    outcome = worker.call(target, descriptions)
    kind = outcome[0]
    assert kind != "crashed", f"{target}{tuple(descriptions)}: {outcome[1]}"
    assert kind != "hung", f"{target}{tuple(descriptions)}: {outcome[1]}"
    if kind == "raised":
        assert outcome[1] in ALLOWED, f"{target}{tuple(descriptions)} raised {outcome[1]}: {outcome[2]}"


@pytest.mark.parametrize("target", sorted(hostile_worker.TARGETS))
def test_hostile_arguments_return_or_raise_a_documented_error(worker, target):
    n = hostile_worker.TARGETS[target][0]

    @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture])
    @given(st.lists(hostile, min_size=n, max_size=n))
    def run(descriptions):
        check(worker, target, descriptions)

    run()
