"""Test support: the fault-injection harness and its probe node."""
