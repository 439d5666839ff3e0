"""From logs to numbers: metrics, results documents (JSON/CSV), thresholds and text tables."""
