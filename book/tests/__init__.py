"""Browser and static tests for the built site (pytest marker: browser)."""
