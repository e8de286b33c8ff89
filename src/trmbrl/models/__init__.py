"""trmbrl.models."""
