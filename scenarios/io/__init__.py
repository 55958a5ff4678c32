"""Output boundary: results on disk (summary.json, CSV), rerun recordings, TOML configs.

Entity paths and CSV column names are formed here and nowhere upstream.
"""
