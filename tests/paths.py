"""Paths the tests share: the repository's root (tests run from any folder)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HANDS = ROOT / "search_spaces" / "hands"
