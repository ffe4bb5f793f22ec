"""The web dashboard: a read-only view of a running rig in the browser (viser)."""
