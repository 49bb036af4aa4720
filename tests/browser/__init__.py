"""Tests that drive the studio page in a headless browser."""
