"""The command line, called in-process as a newcomer would use it."""

import json

import pytest

from handsearch.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("name,dof", [("2F-2RR", 4), ("3F-3RR", 3), ("3F-2UR1RR", 5)])
def test_analyze_json_contract(capsys, name, dof):
    rc, out, _ = run(capsys, "analyze", f"search_spaces/hands/{name}.yaml", "--json")
    assert rc == 0
    d = json.loads(out)
    for key in (
        "name", "object_dof", "cgk_mobility", "idle_dof", "reference_singular", "actuated",
        "uncontrollable_dof", "uncontrollable_motion", "motion", "motion_verdict", "derivation",
    ):
        assert key in d
    assert d["name"] == name and d["object_dof"] == dof


def test_analyze_text_report(capsys):
    rc, out, _ = run(capsys, "analyze", "search_spaces/hands/2F-2RR.yaml")
    assert rc == 0
    assert "object DOF          4" in out
    assert "rotation about the line through C1 and C2" in out


def test_actuators(capsys):
    rc, out, _ = run(capsys, "actuators", "search_spaces/hands/3F-2UR1RR.yaml", "--size", "5", "--json")
    d = json.loads(out)
    assert rc == 0 and d["size"] == 5 and d["total"] == 56
    assert len(d["rigid"]) == 54 and len(d["not_rigid"]) == 2
    assert {"joints", "uncontrollable_dof", "motion"} <= set(d["not_rigid"][0])
    rc, out, _ = run(capsys, "actuators", "search_spaces/hands/2F-2RR.yaml", "--size", "4")
    assert rc == 0 and "A1, B1, A2, B2  1 DOF    1 DOF, finite" in out and "rigid when locked: 0 (generic)" in out


def test_actuators_bad_size(capsys):
    rc, _, err = run(capsys, "actuators", "search_spaces/hands/2F-2RR.yaml", "--size", "9")
    assert rc == 2 and "--size must be between 0 and 4" in err and err.count("\n") == 1


def test_check_json_and_text(capsys):
    rc, out, _ = run(capsys, "check", "search_spaces/hands/3F-3RR.yaml", "--motion", "{T(z)}·{R(C3, y)}·{R(C1, c1c2)}",
                     "--json")
    d = json.loads(out)
    assert rc == 0 and d["verdict"] == "first-order"
    assert set(d) >= {"motion", "verdict", "residuals"}
    assert len(d["residuals"]["claim_in_motion"]) == len(d["residuals"]["scales"])
    rc, out, _ = run(capsys, "check", "search_spaces/hands/2F-2RR.yaml", "--motion", "R(C1,c1c2)", "--locked")
    assert rc == 0 and "finite" in out


@pytest.mark.parametrize(
    "motion,msg",
    [
        ("R(C9,y)", "unknown point 'C9'"),
        ("Q(x)", "unknown subgroup 'Q'"),
        ("R(C1)", "takes 2 argument"),
        ("R(C1,c1c9)", "unknown axis 'c1c9'"),
        ("G(y) G(x)", "join factors"),
        ("S2(C1,y,y)", "independent axes"),
        ("R(C1,(0,0,0))", "non-zero"),
        ("T(#)", "unexpected character"),
    ],
)
def test_check_bad_motion(capsys, motion, msg):
    rc, _, err = run(capsys, "check", "search_spaces/hands/2F-2RR.yaml", "--motion", motion)
    assert rc == 2 and msg in err and err.count("\n") == 1 and "Traceback" not in err


def test_module_entry_point():
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "handsearch", "analyze", "search_spaces/hands/2F-2RR.yaml", "--json"],
        capture_output=True, text=True, check=True,
    )
    assert json.loads(out.stdout)["object_dof"] == 4


def test_bench_bad_space_file(capfd):
    assert main(["bench", "no/such/space.yaml"]) == 2
    assert "no/such/space.yaml: file not found" in capfd.readouterr().err


@pytest.mark.parametrize("args,say", [
    (["--layouts", "-3", "search_spaces/two_finger.yaml"], "--layouts must be >= 1, got -3"),
    (["--repeat", "0", "search_spaces/two_finger.yaml"], "--repeat must be >= 1, got 0"),
    (["--agree", "0", "--quick"], "--agree must be >= 1, got 0")])
def test_bench_bad_counts(args, say, capfd):
    assert main(["bench", *args]) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and say in err


def test_enumerate_bad_space_file(tmp_path, capsys):
    p = tmp_path / "space.yaml"
    p.write_text("name: s\nfingers: 2\npalm: {bases: {pattern: opposed, radius: 30}}\n"
                 "finger: {topologies: [RQ], axes: [y], length: 40, contact: {radius: 15, height: 60}}\n")
    assert main(["enumerate", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "finger.topologies[0]" in err and str(p) in err
