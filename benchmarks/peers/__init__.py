"""Peer benchmarks (TSID, placo) for `wbc bench --peers`; see README.md."""
