"""The example notebook (`examples/notebooks/remus100_zigzag.ipynb`) executes end to end in a
Jupyter kernel of this interpreter and says what it found; the stored copy carries its outputs
(the plots GitHub shows) and they are those of the current code."""

import base64
import json
import math
import pathlib
import sys

import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "examples" / "notebooks" / "remus100_zigzag.ipynb"
CELL_TIMEOUT_S = 120
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
REEXECUTE = f"re-execute it: jupyter-execute --inplace {NOTEBOOK.relative_to(ROOT)}"


def _code_outputs(nb):
    return [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]


def _pngs(nb):
    return [base64.b64decode(o.data["image/png"]) for o in _code_outputs(nb) if "image/png" in o.get("data", {})]


def _stdout(cell):
    return "".join(o.text for o in cell.outputs if o.output_type == "stream" and o.name == "stdout")


def _summary(nb):
    """The JSON line the notebook's last cell (tagged `summary`) prints."""
    cells = [c for c in nb.cells if "summary" in c.metadata.get("tags", [])]
    assert len(cells) == 1, "one cell tagged `summary`"
    return json.loads(_stdout(cells[0]).strip().splitlines()[-1])


def _check_outputs(nb):
    """What any executed copy holds: no error, the three figures as PNG images."""
    errors = [o for o in _code_outputs(nb) if o.output_type == "error"]
    assert not errors, [f"{e.ename}: {e.evalue}" for e in errors]
    assert all(c.execution_count for c in nb.cells if c.cell_type == "code"), "every code cell executed"
    pngs = _pngs(nb)
    # The zig-zag, the steering fit and the diagnosis.
    assert len(pngs) == 3, len(pngs)
    for png in pngs:
        assert png.startswith(PNG_MAGIC) and len(png) > 10_000, len(png)


def test_remus100_zigzag_notebook_executes(tmp_path, monkeypatch):
    # The kernel's runtime files and IPython profile stay out of the home directory.
    monkeypatch.setenv("JUPYTER_RUNTIME_DIR", str(tmp_path / "runtime"))
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    stored = NOTEBOOK.read_bytes()
    nb = nbformat.reads(stored.decode(), as_version=4)
    # A probe cell, in this copy only: which interpreter runs the kernel.
    nb.cells.append(nbformat.v4.new_code_cell("import json, sys\nprint(json.dumps([sys.executable, sys.prefix]))"))
    # Run where Jupyter would: in the notebook's folder (it finds the repository from there).
    client = NotebookClient(
        nb,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},
    )
    client.execute()  # raises CellExecutionError, with the traceback, on a failing cell
    nbformat.write(nb, tmp_path / NOTEBOOK.name)
    assert NOTEBOOK.read_bytes() == stored, "the stored notebook is left as it was"

    executable, prefix = json.loads(_stdout(nb.cells.pop()))
    assert (executable, prefix) == (sys.executable, sys.prefix), "the kernel runs this interpreter"
    _check_outputs(nb)
    out = "".join(_stdout(c) for c in nb.cells if c.cell_type == "code")
    assert "held-out fit:" in out and "findings:" in out

    s = _summary(nb)
    # 100 s at 50 Hz; the log: 2 Hz over t in [20, 100).
    assert s["sim_rows"] == 5001 and math.isclose(s["sim_t_end"], 100.0, abs_tol=1e-9)
    assert s["log_rows"] == 160
    # A 10/10 zig-zag overshoots its 10 deg threshold (the heading keeps turning while the
    # rudder reverses), by less than the 10 deg itself for a vehicle this small (11.2 deg).
    assert 10.0 < s["excursion_deg"] < 20.0, s["excursion_deg"]
    # The identification starts from the HUGIN estimate and predicts the held-out 30 % well:
    # at least 70 % fit on each output (v 91.0, r 79.3, psi 85.1 %).
    assert s["start_method"] == "hugin"
    assert set(s["params"]) == {"a11", "a12", "a21", "a22", "b1", "b2"}
    assert all(math.isfinite(p) for p in s["params"].values()), s["params"]
    assert set(s["fit_percent"]) == {"v", "r", "psi"}
    assert all(f >= 70.0 for f in s["fit_percent"].values()), s["fit_percent"]
    # The identified two-state model is stable: trace < 0 and det > 0 (-0.169 and 1.007).
    p = s["params"]
    assert p["a11"] + p["a22"] < 0.0 and p["a11"] * p["a22"] - p["a12"] * p["a21"] > 0.0, p
    # The diagnosis: symptoms listed, nominal fit >= 70 % (v 90.5, r 80.9 %); the extended model
    # keeps only effects that improve the held-out fit, so it is never worse (0.05 points for the
    # rounding), and equal when no effect is named.
    assert s["symptoms"] >= 1
    nominal, extended = s["nominal_fit_percent"], s["extended_fit_percent"]
    assert set(nominal) == set(extended) == {"v", "r"}
    assert all(f >= 70.0 for f in nominal.values()), nominal
    assert all(extended[k] >= nominal[k] - 0.05 for k in nominal), (nominal, extended)
    if not s["effects"]:
        assert all(abs(extended[k] - nominal[k]) <= 0.05 for k in nominal), (nominal, extended)

    # The stored outputs are those of the current code (same effects, excursion within 0.1 deg,
    # fits within 1 point), so the notebook on GitHub shows what the package computes.
    old = _summary(nbformat.reads(stored.decode(), as_version=4))
    assert old["effects"] == s["effects"], REEXECUTE
    assert abs(old["excursion_deg"] - s["excursion_deg"]) <= 0.1, REEXECUTE
    for key in ("fit_percent", "nominal_fit_percent", "extended_fit_percent"):
        assert old[key].keys() == s[key].keys(), REEXECUTE
        assert all(abs(old[key][k] - s[key][k]) <= 1.0 for k in s[key]), (key, old[key], s[key], REEXECUTE)


def test_stored_notebook_is_executed():
    """GitHub renders the stored notebook as it is: executed, with its plots, without errors,
    small, and with no path of the machine that ran it."""
    text = NOTEBOOK.read_text()
    assert len(text) < 1_000_000, len(text)
    nb = nbformat.reads(text, as_version=4)
    nbformat.validate(nb)
    _check_outputs(nb)
    assert str(ROOT) not in text and "/home/" not in text
