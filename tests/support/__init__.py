"""Helpers shared by the CLI, study and report tests (tiny studies, a cached reference run)."""
