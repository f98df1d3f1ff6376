"""Test oracles: independent (slow) solutions of problems the package solves one way."""
