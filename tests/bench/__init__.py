"""Tests of handsearch.bench: the speed, search-quality and front benches on small samples."""
