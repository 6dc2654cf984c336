"""What only reads results: plots, comparison and export."""
