"""Rerun recordings of finished runs; nothing here is needed to fly."""
