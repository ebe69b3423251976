"""Transports by URL scheme (DESIGN.md section 2)."""
