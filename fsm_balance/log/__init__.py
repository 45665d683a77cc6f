"""Run logs: the rerun recorder, a reader for .rrd files and the thesis-style report."""
