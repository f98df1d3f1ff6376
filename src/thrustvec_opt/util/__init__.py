"""Plumbing every layer uses, and nothing of the mechanism: signals during solves
(``interrupt``), atomic writes and output-path checks (``fileio``), memory estimates and
progress (``resources``), generated blocks in the documentation (``docblocks``) and the
package version (``version``).

May import: ``errors`` only.
"""
