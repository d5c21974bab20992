"""Settlement-law sensitivity study (issue 12)."""
