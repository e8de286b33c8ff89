"""trmbrl.experiments."""
