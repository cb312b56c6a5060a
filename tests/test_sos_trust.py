"""`symhop verify` never imports code that a certificate names (the attack: an
origin target "os:system" would run a shell command during verification)."""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from symhop.cli import main


@pytest.fixture(scope="module")
def bb_run(tmp_path_factory):
    """The bouncing ball's certificate, written once for the tests of this module, and
    what certify printed."""
    cert = tmp_path_factory.mktemp("bb") / "bb.json"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["certify", "--model", "bouncing_ball", "--no-cache", "--out", str(cert)])
    assert code == 0
    return cert, out.getvalue()


@pytest.fixture
def bb_cert(bb_run):
    return bb_run[0]


def test_verify_does_not_run_code_named_by_the_file(tmp_path, capsys, bb_cert):
    cert = bb_cert
    marker = tmp_path / "PWNED"
    data = json.loads(cert.read_text())
    data["origin"]["target"] = "os:system"
    data["origin"]["options"] = {"command": f"touch {marker}"}
    forged = tmp_path / "forged.json"
    forged.write_text(json.dumps(data))
    code = main(["verify", str(forged)])
    out = capsys.readouterr().out
    assert code == 1 and not marker.exists()
    assert "outside the model registry" in out and "--trust-model" in out
    assert main(["verify", str(cert)]) == 0  # the genuine file still verifies


def test_a_huge_rational_is_a_reason_not_a_crash(tmp_path, capsys, bb_cert):
    """Regression: a 5000-digit denominator hit Python's int-parsing limit and
    exited 2 ("cannot read") instead of 1 with the place named."""
    data = json.loads(bb_cert.read_text())

    def first_eps(node):
        if isinstance(node, dict):
            if "eps" in node and isinstance(node["eps"], str):
                return node
            for v in node.values():
                hit = first_eps(v)
                if hit is not None:
                    return hit
        if isinstance(node, list):
            for v in node:
                hit = first_eps(v)
                if hit is not None:
                    return hit
        return None

    holder = first_eps(data)
    assert holder is not None
    holder["eps"] = "0/" + "1" * 5000
    bad = tmp_path / "huge.json"
    bad.write_text(json.dumps(data))
    code = main(["verify", str(bad)])
    out = capsys.readouterr().out
    assert code == 1 and "more than 4000 digits" in out


def test_a_user_model_gets_the_verify_command_that_works(tmp_path, capsys):
    """certify on a model file prints `symhop verify --trust-model ...`; without the
    option, verify says the model was not rebuilt (never "re-extracted")."""
    from test_sos_numbers import MODEL

    model = tmp_path / "cancel.py"
    model.write_text(MODEL)
    cert = tmp_path / "c.json"
    assert main(["certify", "--model", f"{model}:build", "--no-cache",
                 "--out", str(cert)]) == 0
    out = capsys.readouterr().out
    assert f"check it with `symhop verify --trust-model {cert}`" in out
    assert main(["verify", str(cert)]) == 1
    out = capsys.readouterr().out
    assert "re-extracted" not in out and "[not bound: the model it names was not rebuilt]" in out
    assert main(["verify", "--trust-model", str(cert)]) == 0


def test_a_registry_model_gets_the_plain_verify_command(bb_run):
    cert, out = bb_run
    assert f"check it with `symhop verify {cert}`" in out


def test_a_byte_order_mark_is_accepted(tmp_path, capsys, bb_cert):
    cert = bb_cert
    marked = tmp_path / "bom.json"
    marked.write_bytes(b"\xef\xbb\xbf" + cert.read_bytes())
    assert main(["verify", str(marked)]) == 0
    assert "verified:" in capsys.readouterr().out
