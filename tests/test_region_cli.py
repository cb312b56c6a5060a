"""``symhop orbit --certify-region`` and ``symhop verify`` of a region certificate."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("flint")

from symhop.cli import main  # noqa: E402


@pytest.mark.parametrize("extra, message", [
    (["--region-boxes", "0"], "--region-boxes must be >= 1"),
    (["--certificate", "out.txt"], "--certificate must name a .json file"),
    (["--workers", "0"], "--workers must be >= 1"),
])
def test_bad_region_options_exit_2_before_any_work(extra, message, tmp_path, capsys):
    code = main(["orbit", "--model", "van_der_pol", "--certify-region", *extra])
    assert code == 2
    assert message in capsys.readouterr().err


def test_non_positive_shrink_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["orbit", "--model", "van_der_pol", "--certify-region", "--region-shrink", "0"])
    assert exc.value.code == 2
    assert "--region-shrink: must be > 0" in capsys.readouterr().err


def test_a_model_without_a_cycle_is_refused(capsys):
    assert main(["orbit", "--model", "bouncing_ball", "--no-fd", "--certify-region"]) == 2
    assert "needs the cycle's fixed point" in capsys.readouterr().err


def test_a_hopper_law_with_switches_is_refused_before_any_work(tmp_path, capsys):
    """The region's enclosures have one closed loop per contact set; the paper's law with
    psi = sign splits them by its switches (it raised an IndexError before)."""
    cert = tmp_path / "r.json"
    assert main(["orbit", "--controller", "paper", "--certify-region",
                 "--certificate", str(cert)]) == 2
    assert "laws without switches" in capsys.readouterr().err
    assert not cert.exists()


def test_van_der_pol_region_certifies_writes_and_verifies(tmp_path, capsys):
    cert = tmp_path / "vdp.json"
    code = main(["orbit", "--model", "van_der_pol", "--no-fd", "--certify-region",
                 "--region-half", "2e-3", "--workers", "1", "--certificate", str(cert), "--json"])
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert code == 0 and out["certified"], out
    doc = json.loads(cert.read_text())
    assert doc["format"] == "symhop.region/3" and len(doc["boxes"]) == 1
    assert main(["verify", str(cert)]) == 0
    assert capsys.readouterr().out.startswith("verified: ")
    doc["boxes"][0]["dp"][0][0] = [doc["boxes"][0]["dp"][0][0][0]] * 2  # shrink to a point
    cert.write_text(json.dumps(doc))
    assert main(["verify", str(cert)]) == 1
    assert "rejected: " in capsys.readouterr().out
    # a duplicate key: json.load would keep the last of two 'certified'
    text = cert.read_text().replace('"certified": true', '"certified": false, "certified": true')
    cert.write_text(text)
    assert main(["verify", str(cert)]) == 1
    assert "appears twice" in capsys.readouterr().out
