"""trmbrl.planning."""
