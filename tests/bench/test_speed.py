"""The speed bench's pieces: the Pinocchio baseline and the judge comparison agree with the
screen, one space's figures carry their context, and the bench layer imports nothing heavy."""

import subprocess
import sys

from handsearch.bench import speed

QS = "search_spaces/quickstart.yaml"


def test_bench_pieces_agree_on_a_small_sample():
    """The bench's Pinocchio baseline and its judge comparison agree with the screen."""
    pin = speed.pinocchio_rate(QS, layouts=6)
    assert pin["checked"] >= 4 and pin["agree"] == pin["checked"] and pin["rate"] > 0
    ag = speed.agreement(QS, 6)
    assert ag["checked"] >= 3 and ag["agree"] == ag["checked"]


def test_space_rate_is_the_screen_rate_with_its_context():
    r = speed.space_rate(QS, layouts=32, repeat=1)
    assert list(r) == ["space", "layouts", "rate", "lapack_s", "lapack_share", "lapack_ceiling", "peak_rss_mb",
                       "kernels", "kernels_status", "blas"]
    assert r["rate"] > 0 and r["peak_rss_mb"] > 0 and r["kernels"] in ("compiled", "numpy")


def test_passed_needs_every_check():
    ok = {"screening_agrees_with_full_engine": True, "pinocchio_agrees": True, "enumerate_ok": True}
    assert speed.passed(ok)
    assert not any(speed.passed({**ok, k: False}) for k in ok)


def test_the_bench_layer_and_its_commands_import_nothing_heavy():
    """The parser is built at every ``handsearch`` call: the bench commands' modules (and
    the bench layer they import) leave pandas, optuna and numba until a bench runs."""
    code = ("import sys, handsearch.bench, handsearch.cli.bench, handsearch.cli.bench_search, "
            "handsearch.cli.bench_front; print(sorted(m for m in ('pandas', 'optuna', 'numba') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
