"""Controller core tests."""
