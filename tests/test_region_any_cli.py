"""``symhop orbit --model NAME --certify-region`` for any model with a return section."""

from __future__ import annotations

import copy
import json

import pytest

pytest.importorskip("flint")

from symhop.cli import main  # noqa: E402


def _run(model: str, cert, *extra: str) -> tuple[int, dict]:
    import io
    import sys
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["orbit", "--model", model, "--no-fd", "--certify-region", "--workers",
                     "1", "--certificate", str(cert), "--json", "--region-samples", "200",
                     *extra])
    sys.stdout.write(buf.getvalue())
    return code, json.loads(buf.getvalue().strip().splitlines()[-1])


@pytest.mark.parametrize("model, extra", [
    ("rimless_wheel", ["--region-half", "0.01", "--region-boxes", "4"]),
    ("compass_gait", ["--region-half", "1e-6"]),
    ("van_der_pol", ["--region-half", "0.01", "--region-boxes", "3"]),
])
def test_any_model_certifies_samples_and_verifies(model, extra, tmp_path, capsys):
    cert = tmp_path / f"{model}.json"
    code, out = _run(model, cert, *extra)
    assert code == 0 and out["certified"], out
    assert out["samples"]["inside"] == out["samples"]["samples"] > 0
    doc = json.loads(cert.read_text())
    assert doc["problem"]["kind"] == "hybrid" and doc["problem"]["origin"]["model"] == model
    capsys.readouterr()
    assert main(["verify", str(cert)]) == 0
    assert capsys.readouterr().out.startswith("verified: ")


@pytest.fixture(scope="module")
def wheel_doc(tmp_path_factory):
    """One certified rimless-wheel core (compiled backend), as its file's JSON."""
    cert = tmp_path_factory.mktemp("wheel") / "w.json"
    code, _ = _run("rimless_wheel", cert, "--region-half", "0.01", "--region-boxes", "4")
    assert code == 0
    return json.loads(cert.read_text())


def _verify_changed(doc: dict, tmp_path, capsys) -> str:
    """``symhop verify`` of ``doc`` written to a file: exit 1 and its output expected."""
    cert = tmp_path / "changed.json"
    cert.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["verify", str(cert)]) == 1
    return capsys.readouterr().out


def test_a_moved_centre_is_rejected_by_verify(wheel_doc, tmp_path, capsys):
    doc = copy.deepcopy(wheel_doc)
    doc["problem"]["centre"] = [(float.fromhex(doc["problem"]["centre"][0]) + 0.3).hex()]
    assert "rejected: " in _verify_changed(doc, tmp_path, capsys)


def test_rimless_wheel_outer_set_chained(tmp_path):
    """The fastest starts of the closed-form basin (v up to v(3 w*)) chained into S."""
    cert = tmp_path / "w.json"
    code, out = _run("rimless_wheel", cert, "--region-half", "0.05", "--region-boxes", "50",
                     "--region-outer", "2.5:2.64", "--region-shrink", "1")
    assert code == 0 and out["drops_converge"], out


@pytest.mark.parametrize("extra, message", [
    (["--region-outer", "1:0"], "--region-outer"),
    (["--region-outer", "a:b"], "--region-outer"),
    (["--region-outer", "0:1,0:1"], "--region-outer needs one LO:HI or 1"),
])
def test_bad_outer_set_exits_2(extra, message, capsys):
    assert main(["orbit", "--model", "rimless_wheel", "--certify-region", *extra]) == 2
    assert message in capsys.readouterr().err


def test_the_certificate_names_its_backend_and_verify_needs_the_same_interval_code(
        wheel_doc, tmp_path, capsys):
    from certify.region.compiled.library import code_digest

    assert wheel_doc["problem"]["backend"] == "compiled"
    assert wheel_doc["problem"]["interval_code"] == code_digest()
    doc = copy.deepcopy(wheel_doc)
    doc["problem"]["interval_code"] = "0" * 64  # made by other interval code
    assert "not this symhop's interval code" in _verify_changed(doc, tmp_path, capsys)


def test_the_arb_backend_certifies_the_same_box_and_its_file_names_no_interval_code(tmp_path):
    cert = tmp_path / "w.json"
    code, out = _run("rimless_wheel", cert, "--region-half", "0.01", "--region-boxes", "4",
                     "--region-backend", "arb")
    assert code == 0 and out["certified"], out
    problem = json.loads(cert.read_text())["problem"]
    assert "backend" not in problem and "interval_code" not in problem
    assert main(["verify", str(cert)]) == 0


@pytest.mark.slow  # 45 s; the report's region page runs, samples and verifies the same core
def test_the_hopper_on_the_events_path_crosses_its_lift_offs_with_their_cascades(tmp_path):
    """Each leg's lift-off guard carries its mode's law, so where one leg lifts off the
    others' guards may jump below zero (a cascade); the window encloses those saltations
    too and proves each lifted leg's touchdown guard >= 0 where it enters the air, and
    the core is certified, sampled and verified."""
    cert = tmp_path / "h.json"
    code, out = _run("hopper", cert, "--controller", "symhop", "--region-path", "events",
                     "--region-half", "1e-6")
    assert code == 0 and out["certified"], out
    assert out["contraction_bound"] < 1
    assert out["samples"]["inside"] == out["samples"]["samples"] > 0
    assert "window:" in " ".join(json.loads(cert.read_text())["problem"]["events"])
    assert main(["verify", str(cert)]) == 0


@pytest.mark.parametrize("model, extra, message", [
    ("van_der_pol", ["--region-path", "contact"], "supplies no contacts"),
    ("hopper", ["--region-path", "events", "--region-drops", "1e-4"], "--region-drops needs"),
])
def test_a_path_the_model_cannot_take_exits_2(model, extra, message, capsys):
    assert main(["orbit", "--model", model, "--certify-region", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_float_maps_outside_a_stated_enclosure_withdraw_the_certificate():
    from symhop.cli.region import _contradicted

    assert _contradicted(None) is None
    assert _contradicted({"samples": 40, "inside": 40, "failed": 0}) is None
    why = _contradicted({"samples": 40, "inside": 37, "failed": 1})
    assert why is not None and why.startswith("3 of 40 float return maps")


def test_a_set_too_wide_to_prove_names_the_options_that_shrink_it(tmp_path, capsys):
    """Van der Pol's S +-0.3 takes more than one step to cross its section: not
    certified (exit 1), and the output names the options a user would change."""
    cert = tmp_path / "wide.json"
    code = main(["orbit", "--model", "van_der_pol", "--no-fd", "--certify-region",
                 "--workers", "1", "--region-half", "0.3", "--certificate", str(cert)])
    out = capsys.readouterr().out
    assert code == 1 and "region of attraction: NOT CERTIFIED: box 0:" in out, out
    assert "a smaller S (--region-half) or more sub-boxes (--region-boxes) may be " \
           "provable" in out, out
    assert json.loads(cert.read_text())["certified"] is False
