"""trmbrl.learning."""
